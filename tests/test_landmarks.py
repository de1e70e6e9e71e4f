"""Zhu-Givan landmarks and the landmark-count heuristic (tamp/heuristics/landmarks.py),
checked against a hand derivation and against Fast Downward's lm_zg on the same task."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import helpers
from tamp.heuristics.landmarks import LandmarkCountHeuristic, zhu_givan_landmarks
from tamp.loading import load
from tamp.planner import solve

DATA = Path(__file__).parent / "data" / "landmarks"
KEY = (DATA / "key-domain.pddl", DATA / "key-1.pddl")


def _facts(task, mask: int) -> set[str]:
    return {task.facts[f] for f in range(len(task.facts)) if mask >> f & 1}


def test_the_key_task_has_the_landmarks_derived_by_hand() -> None:
    """Labels: at-a {at-a}; key-at-b {key-at-b}; at-b {at-b, at-a}; have-key {have-key,
    at-b, at-a, key-at-b}; open {open} | have-key's; at-c {at-c} | open's.  So all six
    facts are landmarks, each ordered before the goal at-c."""
    task = load(*KEY).task
    graph = zhu_givan_landmarks(task)
    assert _facts(task, graph.landmarks) == {"(at-a)", "(at-b)", "(at-c)", "(key-at-b)", "(have-key)", "(open)"}
    goal = task.facts.index("(at-c)")
    assert {task.facts[before] for before, after in graph.orderings() if after == goal} == {
        "(at-a)", "(at-b)", "(key-at-b)", "(have-key)", "(open)"}
    assert all(after == goal for _, after in graph.orderings())


def test_the_landmark_count_falls_by_one_per_landmark_reached_along_the_plan() -> None:
    task = load(*KEY).task
    heuristic = LandmarkCountHeuristic(task)
    state = task.init
    values = [heuristic(state)[0]]  # at-a and key-at-b are true at the start: 4 to go
    by_name = {op.name: op for op in task.operators}
    for name in ("(go-ab)", "(take-key)", "(unlock)", "(go-bc)"):
        operator = by_name[name]
        assert operator in (heuristic(state)[1] or [])  # each step achieves a landmark that is due
        child = operator.apply(state)
        heuristic.notify(state, child)
        state = child
        values.append(heuristic(state)[0])
    assert values == [4.0, 3.0, 2.0, 1.0, 0.0]


def test_a_goal_landmark_made_false_again_counts_again() -> None:
    task = load(*KEY).task
    heuristic = LandmarkCountHeuristic(task)
    by_name = {op.name: op for op in task.operators}
    state = task.init
    for name in ("(go-ab)", "(take-key)", "(unlock)", "(go-bc)"):
        child = by_name[name].apply(state)
        heuristic.notify(state, child)
        state = child
    assert heuristic(state)[0] == 0.0
    # a goal fact deleted after it was reached: required again (a made-up transition)
    at_c = task.facts.index("(at-c)")
    away = state & ~(1 << at_c)
    heuristic.notify(state, away)
    assert heuristic(away)[0] == 1.0


def test_an_unreachable_goal_has_no_landmarks_and_a_dead_end_value(tmp_path: Path) -> None:
    problem = tmp_path / "key-2.pddl"
    problem.write_text("(define (problem key-2) (:domain key) (:init (at-a)) (:goal (at-c)))")
    task = load(KEY[0], problem).task
    assert zhu_givan_landmarks(task) is None
    assert LandmarkCountHeuristic(task)(task.init)[0] == float("inf")


def _fast_downward_zg(domain: Path, problem: Path, folder: Path) -> tuple[int, int]:
    """Fast Downward's lm_zg on the task: (landmarks, orderings)."""
    import up_fast_downward

    driver = Path(up_fast_downward.__file__).parent / "downward" / "fast-downward.py"
    done = subprocess.run([sys.executable, str(driver), str(domain), str(problem), "--search",
                           "eager_greedy([landmark_sum(lm_zg())])"], cwd=folder, capture_output=True, text=True,
                          timeout=120)
    landmarks = re.search(r"Discovered (\d+) landmarks", done.stdout)
    orderings = re.search(r"There are (\d+) landmark orderings", done.stdout)
    assert landmarks and orderings, done.stdout[-3000:]
    return int(landmarks.group(1)), int(orderings.group(1))


@pytest.mark.parametrize("files", [KEY, helpers.example("gripper", "p01"), helpers.example("delivery", "p02"),
                                   helpers.example("blocks", "p03")], ids=["key", "gripper", "delivery", "blocks"])
def test_shipped_tasks_have_as_many_landmarks_and_orderings_as_fast_downward_finds(files, tmp_path: Path) -> None:
    graph = zhu_givan_landmarks(load(*files).task)
    assert (len(graph.facts), len(graph.orderings())) == _fast_downward_zg(*files, tmp_path)


@pytest.mark.benchmarks
@pytest.mark.parametrize("domain, problem", [("gripper", "prob01"), ("logistics00", "probLOGISTICS-4-0"),
                                             ("blocks", "probBLOCKS-4-0"), ("depot", "p01"), ("rovers", "p01")])
def test_ipc_tasks_have_as_many_landmarks_and_orderings_as_fast_downward_finds(
        domain: str, problem: str, tmp_path: Path) -> None:
    domain_file, problem_file = helpers.benchmark(domain, problem)
    graph = zhu_givan_landmarks(load(domain_file, problem_file).task)
    assert (len(graph.facts), len(graph.orderings())) == _fast_downward_zg(domain_file, problem_file, tmp_path)


def test_lama_solves_the_key_task_with_the_landmarks_in_the_statistics() -> None:
    result = solve(*KEY, search="lama")
    assert result.status == "solved" and len(result.plan) == 4
    assert result.statistics["heuristic"] == "hff"
