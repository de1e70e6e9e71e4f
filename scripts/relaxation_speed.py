"""Time hFF's evaluation on the states a LAMA search meets, pure Python against numpy.

For each problem, the default search (lama: lazy GBFS alternating hFF and the landmark
count) runs until it has taken ``--states`` states from its open list; the states hFF was
asked about are kept.  Then hFF evaluates all of them with the pure-Python exploration and
with the numpy one (``tamp.heuristics.vectorized``, forced whatever the task's size), in
alternating rounds so that the load of a shared machine falls on both alike; the figure is
the best round's time per state.  Both must give the same values and preferred operators,
and the script says so.  This is how ``relaxation.VECTORIZED_MIN_OPERATORS`` was chosen.

    python scripts/relaxation_speed.py DOMAIN PROBLEM [DOMAIN PROBLEM ...] --states 300
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tamp.classical import ClassicalSpace  # noqa: E402  (after the path: runs from a checkout)
from tamp.heuristics import relaxation  # noqa: E402
from tamp.heuristics.landmarks import LandmarkCountHeuristic  # noqa: E402
from tamp.loading import load  # noqa: E402
from tamp.search import lama  # noqa: E402
from tamp.search.base import Deadline, SearchStatistics, WorkExhausted  # noqa: E402
from tamp.task import Operator, Task  # noqa: E402


class _Recording:
    """hFF that keeps the states it is asked about."""

    name = "hff"
    admissible = False

    def __init__(self, task: Task) -> None:
        self.heuristic = relaxation.FFHeuristic(task)
        self.states: list[int] = []

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        self.states.append(state)
        return self.heuristic(state)


def search_states(task: Task, count: int) -> list[int]:
    recording = _Recording(task)
    deadline = Deadline(None)
    deadline.work_limit = count
    try:
        lama.search(ClassicalSpace(task), [recording, LandmarkCountHeuristic(task, preferred_operators=False)],
                    deadline, SearchStatistics())
    except WorkExhausted:
        pass
    return recording.states


def timed(heuristic: relaxation.FFHeuristic, states: list[int]) -> tuple[float, list[tuple[float, list[int]]]]:
    """Seconds for all states, and what hFF said of each."""
    said = []
    start = time.perf_counter()
    for state in states:
        value, preferred = heuristic(state)
        said.append((value, [operator.index for operator in preferred or ()]))
    return time.perf_counter() - start, said


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", help="DOMAIN PROBLEM pairs")
    parser.add_argument("--states", type=int, default=300, help="states taken by the search [300]")
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds; the best is shown [5]")
    arguments = parser.parse_args()
    if len(arguments.files) % 2:
        parser.error("give the files as DOMAIN PROBLEM pairs")
    pairs = list(zip(arguments.files[::2], arguments.files[1::2]))
    print(f"{'problem':32} {'operators':>9} {'states':>6} {'python ms':>9} {'numpy ms':>9}  same")
    for domain, problem in pairs:
        task = load(domain, problem).task
        states = search_states(task, arguments.states)
        python = relaxation.FFHeuristic(task)
        python.vectorized = None
        saved = relaxation.VECTORIZED_MIN_OPERATORS
        relaxation.VECTORIZED_MIN_OPERATORS = 0
        try:
            vectorized = relaxation.FFHeuristic(task)
        finally:
            relaxation.VECTORIZED_MIN_OPERATORS = saved
        best = {"python": float("inf"), "numpy": float("inf")}
        same = True
        for _ in range(arguments.rounds):
            seconds, by_python = timed(python, states)
            best["python"] = min(best["python"], seconds)
            if vectorized.vectorized is not None:
                seconds, by_numpy = timed(vectorized, states)
                best["numpy"] = min(best["numpy"], seconds)
                same = same and by_python == by_numpy
        name = f"{Path(problem).parent.name}/{Path(problem).stem}"
        numpy_ms = (f"{best['numpy'] / len(states) * 1e3:9.3f}" if vectorized.vectorized is not None
                    else f"{'-':>9}")
        print(f"{name:32} {len(python.pre_lists):9d} {len(states):6d} {best['python'] / len(states) * 1e3:9.3f} "
              f"{numpy_ms}  {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
