"""Every search engine with every heuristic, optimality of A*, unsolvable tasks, determinism.

Plans are validated on our ground task and by unified-planning (``helpers.assert_valid``).
Optimal costs come from Fast Downward's own optimal planner (``seq-opt-lmcut``, its C++
search) run through up_fast_downward's bundled driver, and, independently of any
planner, from a uniform-cost search over our ground task written in ``helpers``.
"""

from __future__ import annotations

import functools
import json
import os
import re
import subprocess
import sys
from collections import deque
from pathlib import Path

import pytest

import helpers
from helpers import CLASSICAL, REPO, assert_valid, reachable_states, task_optimal_cost
from tamp.heuristics import HEURISTICS
from tamp.loading import load
from tamp.planner import solve
from tamp.search import ENGINES
from tamp.task import Task

ADMISSIBLE = ["hmax", "blind"]
COUNTERS = ["expansions", "generations", "evaluations", "reopenings", "dead_ends", "unrealized", "backtracks"]


def _benchmark(domain: str, problem: str) -> tuple[Path, Path]:
    return helpers.BENCHMARKS / domain / "domain.pddl", helpers.BENCHMARKS / domain / f"{problem}.pddl"


class _Problems(dict):
    """Problem paths by name; asking for an IPC problem without the set skips, saying why."""

    def __getitem__(self, name: str) -> tuple[Path, Path]:
        paths = super().__getitem__(name)
        if paths[0].is_relative_to(helpers.BENCHMARKS_NOT_GIVEN):
            pytest.skip(helpers.MISSING_BENCHMARKS)
        return paths


def _feature(feature: str, problem: str) -> tuple[Path, Path]:
    return CLASSICAL / feature / "domain.pddl", CLASSICAL / feature / f"{problem}.pddl"


# Small problems every configuration solves in well under a second: STRIPS benchmarks and
# our ADL and cost domains (a compiled goal, conditional and universal effects, costs).
MATRIX_PROBLEMS = _Problems({
    "blocks/4-0": _benchmark("blocks", "probBLOCKS-4-0"),
    "gripper/prob01": _benchmark("gripper", "prob01"),
    "miconic/s1-0": _benchmark("miconic", "s1-0"),
    "action-costs/p01": _feature("action-costs", "p01"),
    "road-costs/p02": _feature("road-costs", "p02"),
    "conditional-effects/p02": _feature("conditional-effects", "p02"),
    "disjunction/p03": _feature("disjunction", "p03"),
    "universal-effects/p01": _feature("universal-effects", "p01"),
})

# Problems with an independently known optimum; the cost ones have non-unit costs and a
# cheapest plan that is not a shortest one.
OPTIMAL_PROBLEMS = _Problems({
    "blocks/4-0": _benchmark("blocks", "probBLOCKS-4-0"),
    "blocks/4-1": _benchmark("blocks", "probBLOCKS-4-1"),
    "blocks/4-2": _benchmark("blocks", "probBLOCKS-4-2"),
    "gripper/prob01": _benchmark("gripper", "prob01"),
    "miconic/s1-0": _benchmark("miconic", "s1-0"),
    "miconic/s2-1": _benchmark("miconic", "s2-1"),
    "rovers/p01": _benchmark("rovers", "p01"),
    "action-costs/p01": _feature("action-costs", "p01"),
    "action-costs/p02": _feature("action-costs", "p02"),
    "road-costs/p01": _feature("road-costs", "p01"),
    "road-costs/p02": _feature("road-costs", "p02"),
})
CHEAPEST_NOT_SHORTEST = ["action-costs/p01", "road-costs/p01"]


@functools.cache
def _task(domain: Path, problem: Path) -> Task:
    return load(domain, problem).task


@functools.cache
def fast_downward_optimum(domain: Path, problem: Path, tmp: Path) -> int:
    """The cost of Fast Downward's ``seq-opt-lmcut`` plan (an optimal planner, C++ search)."""
    import up_fast_downward

    driver = Path(up_fast_downward.__file__).parent / "downward" / "fast-downward.py"
    plan_file = tmp / f"{domain.parent.name}-{problem.stem}.plan"
    completed = subprocess.run(
        [sys.executable, str(driver), "--plan-file", str(plan_file), "--alias", "seq-opt-lmcut",
         str(domain), str(problem)], cwd=tmp, capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stdout[-2000:] + completed.stderr[-2000:]
    match = re.search(r"; cost = (\d+)", plan_file.read_text())
    assert match, plan_file.read_text()
    return int(match.group(1))


@pytest.fixture(scope="module")
def fd_tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fast-downward")


def _shortest_length(task: Task) -> int | None:
    """Breadth-first search: the fewest steps to a goal, whatever they cost."""
    depth = {task.init: 0}
    frontier = deque([task.init])
    while frontier:
        state = frontier.popleft()
        if task.is_goal(state):
            return depth[state]
        for operator in task.operators:
            if operator.applicable(state):
                child = operator.apply(state)
                if child not in depth:
                    depth[child] = depth[state] + 1
                    frontier.append(child)
    return None


# --- every engine with every heuristic ------------------------------------------------------

MATRIX = [pytest.param(name, engine, heuristic, id=f"{name}-{engine}-{heuristic}")
          for name in MATRIX_PROBLEMS for engine in ENGINES for heuristic in HEURISTICS]


@pytest.mark.parametrize("name, engine, heuristic", MATRIX)
def test_every_configuration_finds_a_valid_plan(name: str, engine: str, heuristic: str) -> None:
    domain, problem = MATRIX_PROBLEMS[name]
    result = solve(domain, problem, search=engine, heuristic=heuristic, time_limit=60)
    assert result.status == "solved"
    assert result.statistics["search"] == engine and result.statistics["heuristic"] == heuristic
    assert_valid(domain, problem, _task(domain, problem), result.plan, result.cost)


def test_the_matrix_covers_every_engine_and_heuristic() -> None:
    assert {"lazy-gbfs", "gbfs", "astar", "wastar", "dfs"} <= set(ENGINES)
    assert {"hff", "hadd", "hmax", "goalcount", "blind"} <= set(HEURISTICS)


# --- optimality -----------------------------------------------------------------------------

@pytest.mark.parametrize("name", OPTIMAL_PROBLEMS)
def test_independent_optima_agree(name: str, fd_tmp: Path) -> None:
    """The two references agree with each other, so either can catch a wrong A*."""
    domain, problem = OPTIMAL_PROBLEMS[name]
    assert fast_downward_optimum(domain, problem, fd_tmp) == task_optimal_cost(_task(domain, problem))


@pytest.mark.parametrize("heuristic", ADMISSIBLE)
@pytest.mark.parametrize("name", OPTIMAL_PROBLEMS)
def test_astar_with_admissible_heuristic_is_optimal(name: str, heuristic: str, fd_tmp: Path) -> None:
    domain, problem = OPTIMAL_PROBLEMS[name]
    result = solve(domain, problem, search="astar", heuristic=heuristic, time_limit=60)
    assert result.status == "solved"
    assert result.cost == fast_downward_optimum(domain, problem, fd_tmp)
    assert_valid(domain, problem, _task(domain, problem), result.plan, result.cost)


@pytest.mark.parametrize("name", CHEAPEST_NOT_SHORTEST)
def test_cheapest_plan_is_longer_than_the_shortest(name: str) -> None:
    domain, problem = OPTIMAL_PROBLEMS[name]
    task = _task(domain, problem)
    result = solve(domain, problem, search="astar", heuristic="hmax")
    shortest = _shortest_length(task)
    assert shortest is not None and len(result.plan) > shortest
    assert result.cost == task_optimal_cost(task)


@pytest.mark.parametrize("weight", [1.5, 2.0, 4.0])
@pytest.mark.parametrize("name", ["blocks/4-1", "gripper/prob01", "action-costs/p01", "road-costs/p01"])
def test_weighted_astar_stays_within_its_bound(name: str, weight: float) -> None:
    """With an admissible heuristic, weighted A* returns at most ``weight`` times the optimum."""
    domain, problem = OPTIMAL_PROBLEMS[name]
    result = solve(domain, problem, search="wastar", heuristic="hmax", weight=weight)
    assert result.status == "solved"
    assert result.cost <= weight * task_optimal_cost(_task(domain, problem))


def test_weight_one_is_astar() -> None:
    domain, problem = OPTIMAL_PROBLEMS["blocks/4-1"]
    weighted = solve(domain, problem, search="wastar", heuristic="hmax", weight=1.0)
    plain = solve(domain, problem, search="astar", heuristic="hmax")
    assert weighted.plan == plain.plan
    assert all(weighted.statistics[c] == plain.statistics[c] for c in COUNTERS)


# --- unsolvable -----------------------------------------------------------------------------

@pytest.mark.parametrize("engine", list(ENGINES))
@pytest.mark.parametrize("problem", ["p01", "p02"])
def test_unsolvable_problem_is_reported_unsolvable(engine: str, problem: str) -> None:
    domain_path, problem_path = _feature("unsolvable", problem)
    for heuristic in ("hff", "blind"):
        result = solve(domain_path, problem_path, search=engine, heuristic=heuristic)
        assert result.status == "unsolvable", heuristic
        assert result.plan == [] and result.cost is None


@pytest.mark.parametrize("engine", list(ENGINES))
def test_blind_search_of_an_unsolvable_problem_expands_every_reachable_state(engine: str) -> None:
    """p01 is relaxed-solvable, so nothing prunes: the search must exhaust all its states."""
    domain_path, problem_path = _feature("unsolvable", "p01")
    states = reachable_states(_task(domain_path, problem_path))
    assert states == 5  # as the problem file says
    result = solve(domain_path, problem_path, search=engine, heuristic="blind")
    assert result.statistics["expansions"] == states


def _cli(*arguments: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cli.main", "solve", *arguments], cwd=REPO,
                          capture_output=True, text=True, timeout=120, env=env)


def test_cli_reports_unsolvable_with_exit_code_3_and_statistics() -> None:
    domain_path, problem_path = _feature("unsolvable", "p01")
    completed = _cli(str(domain_path), str(problem_path), "--search", "astar", "--heuristic", "blind")
    assert completed.returncode == 3, completed.stderr
    assert "no plan exists" in completed.stdout.lower()
    assert "Expanded 5 state(s)." in completed.stdout
    assert "Generated" in completed.stdout and "Total time" in completed.stdout
    assert "Traceback" not in completed.stderr


def test_cli_json_for_unsolvable() -> None:
    domain_path, problem_path = _feature("unsolvable", "p02")
    completed = _cli(str(domain_path), str(problem_path), "--json")
    assert completed.returncode == 3, completed.stderr
    report = json.loads(completed.stdout)
    assert report["status"] == "unsolvable" and report["plan"] == [] and report["cost"] is None
    # No corridor leads to the key: hFF sees a dead end at once, nothing is expanded.
    statistics = report["statistics"]
    assert (statistics["evaluations"], statistics["dead_ends"], statistics["expansions"]) == (1, 1, 0)


def test_time_limit_gives_timeout_and_exit_code_4(tmp_path: Path) -> None:
    # 14 balls: blind A* cannot finish in half a second (the state space has millions of states).
    domain_path = REPO / "pddl" / "classical" / "examples" / "gripper" / "domain.pddl"
    balls = [f"ball{k}" for k in range(1, 15)]
    problem_path = tmp_path / "gripper-14.pddl"
    problem_path.write_text(
        "(define (problem gripper-14) (:domain gripper)\n"
        f"  (:objects rooma roomb left right {' '.join(balls)})\n"
        "  (:init (room rooma) (room roomb) (gripper left) (gripper right) (free left) (free right) (at-robby rooma) "
        + " ".join(f"(ball {b}) (at {b} rooma)" for b in balls) + ")\n"
        f"  (:goal (and {' '.join(f'(at {b} roomb)' for b in balls)})))\n")
    result = solve(domain_path, problem_path, search="astar", heuristic="blind", time_limit=0.5)
    assert result.status == "timeout"
    assert result.statistics["total_time"] < 5
    completed = _cli(str(domain_path), str(problem_path), "--search", "astar", "--heuristic", "blind",
                     "--time-limit", "0.5", "--quiet")
    assert completed.returncode == 4, completed.stderr


# --- determinism ----------------------------------------------------------------------------

@pytest.mark.parametrize("engine", list(ENGINES))
def test_same_run_twice_gives_the_same_plan_and_counters(engine: str) -> None:
    domain, problem = MATRIX_PROBLEMS["gripper/prob01"]
    first = solve(domain, problem, search=engine, heuristic="hff")
    second = solve(domain, problem, search=engine, heuristic="hff")
    assert first.plan == second.plan
    assert [first.statistics[c] for c in COUNTERS] == [second.statistics[c] for c in COUNTERS]


@pytest.mark.parametrize("name", ["disjunction/p02", "universal-effects/p01", "depot/p01"])
def test_runs_in_separate_processes_agree_whatever_the_hash_seed(name: str) -> None:
    """Python randomises string hashing per process: no order may depend on it.

    The disjunction problem has several operators of one name (split preconditions),
    whose order Fast Downward's grounding decides.
    """
    domain, problem = _Problems({**MATRIX_PROBLEMS, "disjunction/p02": _feature("disjunction", "p02"),
                                 "depot/p01": _benchmark("depot", "p01")})[name]
    reports = []
    for seed in ("1", "2", "3"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        completed = _cli(str(domain), str(problem), "--json", env=env)
        assert completed.returncode == 0, completed.stderr
        report = json.loads(completed.stdout)
        reports.append((report["plan"], [report["statistics"][c] for c in COUNTERS]))
    assert reports[0] == reports[1] == reports[2]


def test_the_alternating_open_list_takes_turns_and_a_boost_gives_the_preferred_queue_extra_turns() -> None:
    from tamp.search.open_list import EAGER_BOOST, LAZY_BOOST, AlternatingOpenList

    assert (EAGER_BOOST, LAZY_BOOST) == (0, 1000)  # Fast Downward's eager_greedy and lazy_greedy defaults
    queue = AlternatingOpenList(boost=3)
    for k in range(10):
        queue.push((k, k, "regular"), False)
        queue.push((10 + k, 10 + k, "preferred"), True)
    taken = [queue.pop()[2] for _ in range(4)]
    assert taken == ["regular", "preferred", "regular", "preferred"]  # turns, no boost yet
    queue.boost()
    queue.boost()  # boosts add up: six preferred turns in a row
    assert [queue.pop()[2] for _ in range(7)] == ["preferred"] * 6 + ["regular"]
    unboosted = AlternatingOpenList(boost=0)
    unboosted.push((0, 0, "regular"), False)
    unboosted.push((1, 1, "preferred"), True)
    unboosted.boost()
    assert unboosted.pop()[2] == "regular"  # a zero boost changes nothing


def test_the_type_based_queue_pops_every_entry_once_sampling_types_uniformly() -> None:
    from tamp.search.open_list import TypeBuckets

    queue = TypeBuckets(seed=7)
    for k in range(1000):  # type (0, 0) holds 999 entries, type (1, 5) one
        queue.push((0, 0) if k else (1, 5), (k,))
    first = [queue.pop()[0] for _ in range(20)]
    assert 0 in first  # one type of two: half the pops go to it until it is empty
    rest = [queue.pop()[0] for _ in range(980)]
    assert sorted(first + rest) == list(range(1000)) and len(queue) == 0 and not queue.kinds
    again = TypeBuckets(seed=7)
    for k in range(1000):
        again.push((0, 0) if k else (1, 5), (k,))
    assert [again.pop()[0] for _ in range(20)] == first  # its own seeded generator: deterministic


def test_the_type_based_queue_takes_its_turn_in_the_alternation() -> None:
    from tamp.search.open_list import PriorityAlternation, TypeBuckets

    queue = PriorityAlternation([False, True], boost=1000, typed=TypeBuckets())
    for k in range(6):
        queue.push([k, k], (k, f"entry{k}"), preferred=False, kind=(k, 1))
    taken = [queue.pop() for _ in range(3)]  # regular, (preferred-only is empty), type-based, regular
    assert taken[0] == (0, "entry0") and taken[2] == (1, "entry1")
    assert taken[1][1] in {f"entry{k}" for k in range(6)}  # a random entry of a random type


def _loaded_after(run: str, names: tuple[str, ...]) -> list[str]:
    """Which of ``names`` are in sys.modules after the Python lines ``run``, in a fresh process."""
    code = f"import json, sys\n{run}\nprint(json.dumps(sorted(name for name in {names!r} if name in sys.modules)))\n"
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


GRIPPER = (str(REPO / "pddl/classical/examples/gripper/domain.pddl"),
           str(REPO / "pddl/classical/examples/gripper/p01.pddl"))


def test_a_classical_run_imports_no_geometry_validation_or_robotics_library() -> None:
    """Start-up: `tamp solve` on a classical task loads neither unified-planning (only
    --validate needs it) nor NumPy, PyBullet, FCL, OMPL, the attachments or the geometric
    backtrackers."""
    run = ("import cli.main\n"
           "from tamp.planner import solve\n"
           f"assert solve({GRIPPER[0]!r}, {GRIPPER[1]!r}).status == 'solved'")
    heavy = ("unified_planning", "numpy", "scipy", "pybullet", "fcl", "ompl", "PIL", "attachments", "tamp.geometric",
             "tamp.hybrid", "tamp.backtracking.informed", "experiments", "lab", "matplotlib")
    assert _loaded_after(run, heavy) == []


def test_tamp_solve_loads_only_its_own_command() -> None:
    """Start-up: the other commands' modules (compare imports subprocess, tempfile, ...) stay unloaded."""
    run = ("import cli.main\n"
           "try:\n"
           f"    cli.main.main(['solve', {GRIPPER[0]!r}, {GRIPPER[1]!r}, '-q'])\n"
           "except SystemExit as end:\n"
           "    assert end.code == 0, end.code")
    assert _loaded_after(run, ("cli.compare_command", "cli.attachments_command", "experiments")) == []


def test_a_classical_tamp_solve_loads_no_attachment_machinery_and_no_traceback_printer() -> None:
    """Start-up: without a (:modules ...) section the attachment API is not imported, and the
    error reporter imports traceback only for --debug."""
    run = ("import cli.main\n"
           "try:\n"
           f"    cli.main.main(['solve', {GRIPPER[0]!r}, {GRIPPER[1]!r}, '--json', '--time-limit', '60'])\n"
           "except SystemExit as end:\n"
           "    assert end.code == 0, end.code")
    assert _loaded_after(run, ("tamp.attachment", "tamp.modules", "tamp.registry", "traceback", "click")) == []


# --- anytime improvement --------------------------------------------------------------------

@pytest.mark.parametrize("domain, problem", [("delivery", "p02"), ("delivery", "p03"), ("gripper", "p03")])
def test_anytime_plans_get_strictly_cheaper_and_the_last_is_proven_optimal(domain: str, problem: str) -> None:
    domain_file, problem_file = helpers.example(domain, problem)
    task = _task(domain_file, problem_file)
    result = solve(domain_file, problem_file, anytime=True, time_limit=120)
    plans = result.statistics["anytime"]["plans"]
    costs = [plan["cost"] for plan in plans]
    assert len(costs) >= 2 and all(a > b for a, b in zip(costs, costs[1:]))  # the first plan is improved on
    assert result.statistics["anytime"]["optimal"] is True
    assert result.cost == costs[-1] == task_optimal_cost(task)
    assert_valid(domain_file, problem_file, task, result.plan, result.cost)


def test_anytime_writes_each_better_plan_ipc_style(tmp_path: Path) -> None:
    domain_file, problem_file = helpers.example("delivery", "p03")
    plan_file = tmp_path / "plan"
    done = _cli(str(domain_file), str(problem_file), "--anytime", "--time-limit", "60", "--plan-file",
                str(plan_file))
    assert done.returncode == 0, done.stderr
    numbered = sorted(tmp_path.glob("plan.*"), key=lambda path: int(path.suffix[1:]))
    assert len(numbered) >= 2
    costs = [int(re.search(r"; cost = (\d+)", path.read_text()).group(1)) for path in numbered]
    assert all(a > b for a, b in zip(costs, costs[1:]))
    assert plan_file.read_text() == numbered[-1].read_text()  # the best, also under the plain name
    for number, cost in enumerate(costs, start=1):
        assert f"plan {number}: cost {cost}," in done.stderr
    task = _task(domain_file, problem_file)
    steps = [tuple(line.strip("()").split()) for line in numbered[-1].read_text().splitlines() if line.startswith("(")]
    assert helpers.replay_on_task(task, steps) == costs[-1]


def test_anytime_is_refused_for_a_domain_with_attachments() -> None:
    done = _cli(str(REPO / "pddl" / "robot" / "domain.pddl"), str(REPO / "pddl" / "robot" / "demo1.pddl"),
                "--anytime")
    assert done.returncode == 2 and "--anytime improves plans of classical tasks" in done.stderr


def test_a_classical_tamp_solve_imports_no_module_it_does_not_use(tmp_path: Path) -> None:
    """Start-up (issue 10): `tamp solve` on a classical task, as `tamp compare` runs it, imports
    neither dataclasses (with inspect, ast, dis and tokenize, about 10 ms; ``tamp.records``), nor
    shutil (argparse's default help formatter and the translator's argument parser bring it,
    ``tamp.parsing.TRANSLATOR_DEFAULTS``), nor random (only the type-based queue needs it)."""
    plan_file = tmp_path / "plan.txt"
    run = ("import cli.main\n"
           "try:\n"
           f"    cli.main.main(['solve', {GRIPPER[0]!r}, {GRIPPER[1]!r}, '--json', '--plan-file', {str(plan_file)!r},"
           " '--time-limit', '60'])\n"
           "except SystemExit as end:\n"
           "    assert end.code == 0, end.code")
    unused = ("dataclasses", "inspect", "ast", "dis", "tokenize", "shutil", "random")
    assert _loaded_after(run, unused) == []
    assert plan_file.read_text().startswith("(")
