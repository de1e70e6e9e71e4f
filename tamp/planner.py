"""The planner's front door: files in, plan and statistics out.

``solve`` is what the command line, the unified-planning engine and ``tamp compare`` call.
It never prints; the caller decides how to show the result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tamp.records import Record, as_dict
from tamp.search.base import (SOLVED, TIMEOUT, UNSOLVABLE, Deadline, SearchResult, SearchStatistics,
                              SearchTimeout)

if TYPE_CHECKING:
    from tamp.heuristics.base import Heuristic
    from tamp.task import Task

DEFAULT_SEARCH = "lama"
BUILT_IN_OPTIONS = {"scene", "render", "program"}  # set by --scene, --render, --program
HYBRID_SEARCH = "dfs"
DEFAULT_HEURISTIC = "hff"
# With attachments: the landmark count, which requires again a goal fact an action undid
# (the RA-L blocksworld's towers built, taken down to make room, and built again), where
# hFF's depth-first search wanders among block placements it cannot tell apart (README).
HYBRID_HEURISTIC = "lmcount"

__all__ = ["PlanResult", "solve", "SOLVED", "UNSOLVABLE", "TIMEOUT", "DEFAULT_SEARCH", "DEFAULT_HEURISTIC",
           "HYBRID_HEURISTIC"]


class PlanResult(Record):
    _fields = ("status", "plan", "cost", "statistics", "search_result", "details", "package_text", "observed")

    def __init__(self, status: str, plan: list[tuple[str, ...]] | None = None, cost: int | None = None,
                 statistics: dict[str, Any] | None = None, search_result: SearchResult | None = None,
                 details: list[dict[str, Any]] | None = None, package_text: dict[str, list[str]] | None = None,
                 observed: dict[str, frozenset[tuple[str, ...]]] | None = None) -> None:
        self.status = status
        self.plan: list[tuple[str, ...]] = [] if plan is None else plan  # (action, arg, ...) per step
        self.cost = cost
        self.statistics: dict[str, Any] = {} if statistics is None else statistics
        self.search_result = search_result
        # Per step: cursor index and witness (hybrid).
        self.details: list[dict[str, Any]] = [] if details is None else details
        # Per attachment package with statistics: its figures (statistics["packages"]) as lines to print.
        self.package_text: dict[str, list[str]] = {} if package_text is None else package_text
        # The initial atoms of observed fluents (tamp.observation), when the domain has any.
        self.observed = observed

    def plan_lines(self) -> list[str]:
        return ["(" + " ".join(step) + ")" for step in self.plan]

    def ipc_text(self) -> str:
        lines = self.plan_lines()
        unit = self.statistics.get("unit_cost", True)
        lines.append(f"; cost = {self.cost} ({'unit cost' if unit else 'general cost'})")
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict[str, Any]:
        result = {"status": self.status, "plan": self.plan_lines(), "cost": self.cost,
                  "statistics": self.statistics}
        if self.details:
            result["steps"] = self.details
        return result


# What a run is doing, as SolveMonitor.phase, in words (for a message at the time limit).
PHASES = {
    "starting": "starting",
    "loading": "parsing and grounding the problem and loading its attachments",
    "setup": "building the initial geometric state",
    "search": "searching",
    "outputs": "writing the plan's outputs (--program, --render)",
    "validation": "validating the plan",
    "plan-file": "writing the plan file",
    "printing": "printing the result",
    "done": "done",
}


class SolveMonitor(Record):
    """How far a run of ``solve`` has got, readable from another thread.

    The command line's watchdog (``cli.watchdog``) reads it when the time limit has passed
    and the run has not ended, to say what is known: the phase, the times and counters so
    far, and the plan if the search found one (``result``, set before the plan outputs are
    written).  ``solve`` fills it in; the caller may set ``phase`` for its own later steps.
    """

    _fields = ("phase", "start", "search", "heuristic", "loaded", "space", "hybrid", "stats", "search_start",
               "setup_end", "result")

    def __init__(self, phase: str = "starting", start: float | None = None, search: str | None = None,
                 heuristic: str | None = None, loaded: Any = None, space: Any = None, hybrid: bool = False,
                 stats: SearchStatistics | None = None, search_start: float | None = None,
                 setup_end: float | None = None, result: "PlanResult | None" = None) -> None:
        self.phase = phase
        self.start: float = time.perf_counter() if start is None else start
        self.search = search
        self.heuristic = heuristic
        self.loaded = loaded
        self.space = space
        self.hybrid = hybrid
        self.stats = stats
        self.search_start = search_start
        self.setup_end = setup_end
        self.result = result

    def snapshot(self) -> "PlanResult":
        """What is known now, as a result with status ``timeout``; the plan too, if one was found."""
        now = time.perf_counter()
        found = self.result
        if found is not None:
            statistics = {**found.statistics, "total_time": round(now - self.start, 6)}
            plan, cost, details, text = found.plan, found.cost, found.details, found.package_text
        else:
            statistics = _statistics(self, now, None, None)
            plan, cost, details = [], None, []
            text = _package_text(self.space, statistics)
        statistics["timeout_phase"] = self.phase
        return PlanResult(TIMEOUT, plan, cost, statistics, None, details, text)


def solve(domain: str | Path, problem: str | Path, search: str | None = None,
          heuristic: str | None = None, time_limit: float | None = None,
          weight: float = 2.0, progress: "Callable[[str], None] | None" = None,
          attachments: tuple[str, ...] = (), resolutions: dict[str, int] | None = None,
          geometric_backtracking: bool = True, options: dict[str, str] | None = None,
          trace: bool = False, backtracking: str | None = None, deepen_resolution: bool = False,
          monitor: SolveMonitor | None = None, started: float | None = None, anytime: bool = False,
          on_plan: "Callable[[PlanResult, int], None] | None" = None) -> PlanResult:
    """Load, ground and search.  Raises ``tamp.sexpr.InputError`` on bad input or options.

    ``search`` None picks the default: LAMA's first iteration for classical tasks, depth-first search
    (the seed paper's progressive search) for tasks with attachments; ``heuristic`` None,
    hFF for classical tasks and the landmark count for tasks with attachments.  ``backtracking``
    names the geometric backtracker (``tamp.backtracking``; default informed);
    ``geometric_backtracking=False`` is the older spelling of ``backtracking="off"``.
    ``deepen_resolution`` (``--resolution auto``) starts with one sample per checker and
    doubles them after each search without a plan, up to ``resolutions``.
    ``time_limit`` counts from ``started`` (a ``time.perf_counter()`` value, e.g. when the
    process started), else from this call.  ``anytime`` (classical tasks) goes on after the
    first plan with weighted A* iterations that look only for cheaper plans
    (``tamp.anytime``) until the time limit, or until the best plan is proven optimal;
    ``on_plan(result, number)`` is called with each better plan as it is found (number 1 is
    the first plan), and ``statistics["anytime"]`` lists them all.  ``monitor``, if given, is kept up to date
    (``SolveMonitor``).
    """
    from tamp.backtracking import BACKTRACKERS, DEFAULT_BACKTRACKING
    from tamp.grounding import GOAL_ACTION
    from tamp.heuristics import HEURISTICS, make_heuristic
    from tamp.loading import load
    from tamp.search import ENGINES, LAMA_ENGINES, run_engine
    from tamp.search.alternatives import TurnsReport, goal_operators, search_in_turns
    from tamp.sexpr import InputError

    if search is not None and search not in ENGINES:
        raise InputError(f"unknown search '{search}'; choose one of {', '.join(ENGINES)}")
    backtracking = backtracking or (DEFAULT_BACKTRACKING if geometric_backtracking else "off")
    if backtracking not in BACKTRACKERS:
        raise InputError(f"unknown backtracking '{backtracking}'; choose one of {', '.join(BACKTRACKERS)}")
    if heuristic is not None and heuristic not in HEURISTICS:
        raise InputError(f"unknown heuristic '{heuristic}'; choose one of {', '.join(HEURISTICS)}")
    monitor = monitor if monitor is not None else SolveMonitor()
    start = monitor.start = time.perf_counter()
    monitor.search, monitor.heuristic = search, heuristic
    monitor.phase = "loading"
    # The limit is for the whole run: loading, grounding and building the geometric state count.
    limit_start = start if started is None else min(started, start)
    prepared: dict[str, Any] = {}  # the initial geometric state, when observed fluents needed it early

    def phase(name: str) -> None:
        monitor.phase = name

    observe = init_observer(prepared, Path(domain), Path(problem), resolutions or {}, options or {}, phase)
    try:
        loaded = load(domain, problem, attachments,
                      deadline=None if time_limit is None else limit_start + time_limit, before_grounding=observe)
    except SearchTimeout:
        statistics = _statistics(monitor, time.perf_counter(), None, None)
        statistics["timeout_phase"] = monitor.phase
        monitor.result = PlanResult(TIMEOUT, statistics=statistics, search_result=SearchResult(TIMEOUT))
        monitor.phase = "done"
        return monitor.result
    task = loaded.task
    hybrid = loaded.bindings is not None
    search = search or (HYBRID_SEARCH if hybrid else DEFAULT_SEARCH)
    heuristic = heuristic or (HYBRID_HEURISTIC if hybrid else DEFAULT_HEURISTIC)
    monitor.heuristic = heuristic
    search_start = time.perf_counter()
    monitor.loaded, monitor.hybrid, monitor.search, monitor.search_start = loaded, hybrid, search, search_start
    if not hybrid and set(options or {}) - {"scene"}:
        option = sorted(set(options or {}) - {"scene"})[0]
        also = (": without attachment packages nothing writes robot programs or pictures"
                if option in ("program", "render") else "")
        raise InputError(f"--{option} was given but the domain declares no external predicates "
                         f"(no (:modules ...) section){also}")
    if hybrid and anytime:
        raise InputError("--anytime improves plans of classical tasks; this domain declares external predicates "
                         "(a (:modules ...) section)")
    if not hybrid and (resolutions or attachments or deepen_resolution):
        option = "--resolution" if resolutions or deepen_resolution else "--attachments"
        raise InputError(f"{option} was given but the domain declares no external predicates "
                         f"(no (:modules ...) section)")
    if hybrid:
        _check_plan_output_options(loaded.bindings, options or {})
        monitor.phase = "setup"
        space = hybrid_space(loaded, Path(domain), Path(problem), resolutions or {}, backtracking,
                              options or {}, trace, deepen_resolution, prepared)
    else:
        from tamp.classical import ClassicalSpace
        monitor.phase = "search"
        space = ClassicalSpace(task)
    setup_end = time.perf_counter()  # the initial (geometric) state is built: planning starts
    monitor.space, monitor.setup_end = space, setup_end
    monitor.phase = "search"
    def estimator_for(task: Task) -> Heuristic:
        estimator = make_heuristic(heuristic, task)
        if search in LAMA_ENGINES and heuristic != "lmcount":  # LAMA alternates the heuristic with the landmark count
            from tamp.heuristics.base import Alternated
            from tamp.heuristics.landmarks import LandmarkCountHeuristic

            # As Fast Downward's lama-first (lmcount(..., pref=false)): the preferred operators
            # are the other heuristic's; those of the landmarks cost a second relaxed exploration
            # per state and, measured on depot, changed no expansion.
            estimator = Alternated([estimator, LandmarkCountHeuristic(task, preferred_operators=False)])
        return estimator

    in_turns = hybrid and len(goal_operators(task, GOAL_ACTION)) > 1
    estimator = None if in_turns else estimator_for(task)
    turns = TurnsReport(0)
    remaining = None if time_limit is None else max(0.0, time_limit - (time.perf_counter() - limit_start))
    stats = monitor.stats = SearchStatistics()

    def report(elapsed: float) -> None:
        progress(f"[{elapsed:7.1f} s] {stats.expansions} expanded, {stats.evaluations} evaluated, "
                 f"{stats.generations} generated")

    deadline = Deadline(remaining, progress=report if progress is not None else None)
    if hybrid:
        space.calls.deadline = deadline
    try:
        if in_turns:  # a disjunctive goal with attachments: its alternatives in turns
            result = search_in_turns(space, task, GOAL_ACTION, estimator_for,
                                     lambda view, h, limit, counts: run_engine(search, view, h, limit, counts, weight),
                                     deadline, stats, turns)
        else:
            result = run_engine(search, space, estimator, deadline, stats, weight)
            # A hybrid search may be run again with more effort (tamp.hybrid.HybridSpace.deepen).
            while result.status == UNSOLVABLE and hybrid and space.deepen():
                if progress is not None:  # a long run says why it starts again
                    progress(f"[{time.perf_counter() - limit_start:7.1f} s] no plan in pass "
                             f"{space.statistics.passes - 1}, in which {space.deepened_because}: "
                             f"searching again with {space.effort()}")
                result = run_engine(search, space, estimator, deadline, stats, weight)
    except SearchTimeout:
        result = SearchResult(TIMEOUT, statistics=stats)
    improvements = None
    if anytime and result.status == SOLVED:
        result, improvements = _improve(result, space, heuristic, search, task, stats, remaining, search_start,
                                        monitor, on_plan, prepared)
    end = time.perf_counter()
    kept = [(k, op) for k, op in enumerate(result.plan) if op.schema != GOAL_ACTION]
    steps = [(op.schema, *op.args) for _, op in kept]
    solved = result.status == SOLVED
    statistics = _statistics(monitor, end, result, len(steps) if solved else None)
    if improvements is not None:
        statistics["anytime"] = improvements
    if in_turns:
        statistics["goal_alternatives"] = as_dict(turns)
    if result.status == TIMEOUT:
        statistics["timeout_phase"] = monitor.phase
    details: list[dict[str, Any]] = []
    if hybrid:
        if solved:
            for k, op in kept:
                state = result.states[k + 1]
                details.append({"action": "(" + " ".join((op.schema, *op.args)) + ")",
                                "cursor_index": state.index if state.index >= 0 else None,
                                "witness": to_jsonable(state.witness)})
        if trace:
            from dataclasses import asdict  # the trace's events are tamp.geometric's dataclasses

            statistics["trace"] = [asdict(event) for event in space.trace or []]
    planned = PlanResult(result.status, steps, result.cost if solved else None, statistics, result, details,
                         _package_text(space if hybrid else None, statistics), prepared.get("observed"))
    if hybrid and solved:
        monitor.result = planned  # known from now on, even if writing the outputs never ends
        monitor.phase = "outputs"
        statistics["outputs"], errors = _plan_outputs(space, result.states, kept)
        if errors:
            statistics["output_errors"] = errors
    monitor.result = planned
    monitor.phase = "done"
    return planned


def _statistics(monitor: SolveMonitor, end: float, result: SearchResult | None, plan_length: int | None
                ) -> dict[str, Any]:
    """The statistics block's figures at ``end``; those of phases not reached are None."""
    loaded = monitor.loaded
    task = loaded.task if loaded is not None else None
    stats = monitor.stats or SearchStatistics()
    solved = result is not None and result.status == SOLVED
    statistics: dict[str, Any] = {
        "search": monitor.search, "heuristic": monitor.heuristic,
        "parse_time": round(loaded.times.parse, 6) if loaded is not None else None,
        "ground_time": round(loaded.times.ground, 6) if loaded is not None else None,
        "search_time": round(end - monitor.search_start, 6) if monitor.search_start is not None else None,
        "total_time": round(end - monitor.start, 6),
        "facts": len(task.facts) if task is not None else None,
        "operators": len(task.operators) if task is not None else None,
        **as_dict(stats),
        "plan_length": plan_length if solved else None,
        "plan_cost": result.cost if solved else None,
        "unit_cost": not task.has_action_costs if task is not None else None,
    }
    space = monitor.space
    if monitor.hybrid and space is not None and hasattr(space, "statistics"):
        geometry = _table1_columns(space, stats, statistics, plan_length if solved else None)
        geometry["setup_time"] = round(monitor.setup_end - monitor.search_start, 6)
        geometry["planning_time"] = round(end - monitor.setup_end, 6)
        statistics["geometry"] = geometry
        figures = _package_statistics(space)
        if figures:
            statistics["packages"] = figures
    return statistics


ANYTIME_RESERVE = 0.05  # the share of the time limit the anytime search leaves for printing and files


def _improve(first: SearchResult, space, heuristic: str, search: str, task, stats: SearchStatistics,
             remaining: float | None, search_start: float, monitor: SolveMonitor,
             on_plan: "Callable[[PlanResult, int], None] | None", prepared: dict[str, Any]):
    """`tamp.anytime.improve` after the first plan: the best plan, and the list of plans
    found for the statistics (each one also handed to `on_plan` as it comes)."""
    from tamp.anytime import improve
    from tamp.grounding import GOAL_ACTION
    from tamp.heuristics import make_heuristic
    from tamp.search import LAMA_ENGINES

    left = None if remaining is None else max(0.0, remaining - (time.perf_counter() - search_start))
    deadline = Deadline(None if left is None else left * (1.0 - ANYTIME_RESERVE))
    name = "hff" if search in LAMA_ENGINES and heuristic == DEFAULT_HEURISTIC else heuristic

    def reached(result: SearchResult, improvement) -> None:
        steps = [(op.schema, *op.args) for op in result.plan if op.schema != GOAL_ACTION]
        planned = PlanResult(SOLVED, steps, result.cost, {"unit_cost": not task.has_action_costs}, result)
        monitor.result = planned  # what the watchdog prints if the time runs out from here on
        if on_plan is not None:
            on_plan(planned, number[0])
        number[0] += 1

    number = [2]
    if on_plan is not None:
        first_steps = [(op.schema, *op.args) for op in first.plan if op.schema != GOAL_ACTION]
        on_plan(PlanResult(SOLVED, first_steps, first.cost, {"unit_cost": not task.has_action_costs}, first), 1)
    best, found, proven = improve(space, lambda: make_heuristic(name, task), first, deadline, stats, search_start,
                                  reached)
    listed = [{"cost": item.cost, "length": item.length, "time": round(item.seconds, 6),
               "weight": item.weight} for item in found]
    return best, {"plans": listed, "optimal": proven}


def _package_statistics(space) -> dict[str, dict[str, Any]]:
    """Each attachment package's own figures for this run (``AttachmentPackage.statistics``).

    A hook that fails or answers something other than a mapping of names to numbers and
    texts gives ``{"error": why}`` instead: the statistics are a report, and a broken report
    must not lose the plan the search found.
    """
    from tamp.geometric import PASSED_THROUGH, raised_text

    figures: dict[str, dict[str, Any]] = {}
    for package in space.bindings.packages:
        if package.statistics_hook is None:
            continue
        hook = f"the statistics hook of attachment package {package.name}"
        try:
            answer = package.statistics_hook(space.initial_state.geometry)
        except PASSED_THROUGH:
            raise
        except BaseException as error:  # SystemExit too: a package may not end the run
            figures[package.name] = {"error": f"{hook} {raised_text(error)}"}
            continue
        wrong = _wrong_figures(answer)
        figures[package.name] = {"error": f"{hook} {wrong}"} if wrong else dict(answer)
    return figures


def _wrong_figures(answer: Any) -> str | None:
    """What is wrong with a statistics hook's answer (None: it maps names to numbers or texts)."""
    if not isinstance(answer, dict):
        return f"returned a {type(answer).__name__}, not a dict of figures"
    for name, value in answer.items():
        if not isinstance(name, str) or not isinstance(value, int | float | str):
            return f"returned {name!r}: {value!r}; figures are int, float or str under str names"
    return None


def _package_text(space, statistics: dict[str, Any]) -> dict[str, list[str]]:
    """The lines the statistics block prints for each package's figures: its ``statistics_text``
    hook's, else one ``name: value`` line per figure (also when that hook fails)."""
    if not statistics.get("packages"):
        return {}  # a classical run: nothing to import
    from tamp.geometric import PASSED_THROUGH

    text: dict[str, list[str]] = {}
    packages = {package.name: package for package in space.bindings.packages} if space is not None and hasattr(
        space, "bindings") else {}
    for name, figures in statistics.get("packages", {}).items():
        plain = [f"{key}: {value}" for key, value in figures.items()]
        hook = packages[name].statistics_text_hook if name in packages else None
        if hook is None or "error" in figures:
            text[name] = plain
            continue
        try:
            text[name] = [str(line) for line in hook(figures)]
        except PASSED_THROUGH:
            raise
        except BaseException:
            text[name] = plain
    return text


def _check_plan_output_options(bindings, options: dict[str, str]) -> None:
    """--program and --render need a package that writes plan outputs; say so before searching."""
    from tamp.sexpr import InputError

    wanted = [name for name in ("program", "render") if options.get(name)]
    if wanted and not any(package.plan_output_hook is not None for package in bindings.packages):
        names = ", ".join(sorted(package.name for package in bindings.packages)) or "none"
        what = {"program": "robot programs", "render": "pictures"}[wanted[0]]
        raise InputError(f"--{wanted[0]} was given but no attachment package of this domain ({names}) writes "
                         f"plan outputs such as {what} (none registers a plan_output hook)")


def init_observer(prepared: dict[str, Any], domain: Path, problem: Path, resolutions: dict[str, int],
                  options: dict[str, str], phase: "Callable[[str], None] | None" = None) -> "Callable[[Any], None]":
    """The loader's ``before_grounding`` hook: when the domain has observed fluents, build the
    initial geometric state early and decide their initial atoms in it (``_observed_init``),
    into ``prepared`` ("geometry", "context", "observed") for ``hybrid_space`` to reuse.
    ``phase`` hears "setup" while that runs, then "loading" again."""

    def observe(front) -> None:
        if front.bindings is not None and front.bindings.observers:
            if phase is not None:
                phase("setup")
            prepared["geometry"], prepared["context"], prepared["observed"] = _observed_init(
                front, domain, problem, resolutions, options)
            if phase is not None:
                phase("loading")

    return observe


def hybrid_space(loaded, domain: Path, problem: Path, resolutions: dict[str, int], backtracking: str,
                  options: dict[str, str], trace: bool, deepen_resolution: bool, prepared: dict[str, Any]):
    from tamp.backtracking import make_backtracker
    from tamp.hybrid import HybridSpace

    bindings = loaded.bindings
    if "geometry" in prepared:
        geometry, context = prepared["geometry"], prepared["context"]
    else:
        _check_options(bindings, resolutions, options)
        context = _problem_context(loaded, domain, problem, options)
        geometry = _initial_geometry(bindings, context)
    return HybridSpace(loaded.task, bindings, geometry, resolutions, make_backtracker(backtracking), trace, context,
                       deepen_resolution)


def _observed_init(front, domain: Path, problem: Path, resolutions: dict[str, int], options: dict[str, str]):
    """Before grounding: the initial geometric state, and the observed fluents' initial atoms
    decided in it (``tamp.observation``), each change reported on stderr."""
    import sys

    from tamp.geometric import PASSED_THROUGH, AttachmentFailure, raised_text
    from tamp.observation import observe_init
    from tamp.sexpr import InputError

    _check_options(front.bindings, resolutions, options)
    context = _problem_context(front, domain, problem, options)
    geometry = _initial_geometry(front.bindings, context)

    def call(attachment, args: tuple[str, ...]) -> bool:
        try:
            return bool(attachment.function(geometry, args))
        except (InputError, *PASSED_THROUGH):
            raise
        except BaseException as error:  # SystemExit too: a package may not end the run
            raise AttachmentFailure(f"observer {attachment.name}({', '.join(args)}) {raised_text(error)}") from error

    for note in observe_init(front.fd_task, front.bindings.observers, geometry, call):
        sys.stderr.write(note + "\n")
    front.init_atoms = frozenset((atom.predicate, *atom.args) for atom in front.fd_task.init
                                 if hasattr(atom, "predicate") and atom.predicate != "=")
    observed = {predicate: frozenset(atom[1:] for atom in front.init_atoms if atom[0] == predicate)
                for predicate in front.bindings.observers}
    from dataclasses import replace  # a ProblemContext of tamp.attachment

    return geometry, replace(context, init=front.init_atoms), observed


def _problem_context(read, domain: Path, problem: Path, options: dict[str, str]):
    """What packages see of the problem ``read`` (parsed, or loaded: both carry the atoms)."""
    from tamp.attachment import ProblemContext

    return ProblemContext(domain, problem, read.objects, read.init_atoms, read.goal_atoms, options,
                          read.goal_alternatives)


def _check_options(bindings, resolutions: dict[str, int], options: dict[str, str]) -> None:
    from tamp.sexpr import InputError

    unknown = sorted(set(resolutions) - {p for p, a in bindings.attachments.items() if a.kind == "checker"})
    if unknown:
        raise InputError(f"--resolution names {', '.join(unknown)}, which is not a condition checker of this "
                         f"domain (checkers: {', '.join(sorted(_checker_predicates(bindings))) or 'none'})")
    declared = {name for package in bindings.packages for name in package.options} | BUILT_IN_OPTIONS
    unknown_options = sorted(set(options) - declared)
    if unknown_options:
        offered = ", ".join(f"{name} ({package.name})" for package in bindings.packages for name in package.options)
        raise InputError(f"--option {unknown_options[0]}: no attachment package of this domain has that option "
                         f"(options: {offered or 'none'})")


def _initial_geometry(bindings, context) -> Any:
    """The first package's initial geometric state (None without a builder)."""
    from tamp.geometric import PASSED_THROUGH, AttachmentFailure, raised_text
    from tamp.sexpr import InputError

    for package in bindings.packages:
        if package.initial_state_builder is not None:
            try:
                return package.initial_state_builder(context)
            except (InputError, *PASSED_THROUGH):
                raise
            except BaseException as error:  # SystemExit too: a package may not end the run
                raise AttachmentFailure(f"attachment package {package.name} could not build the initial "
                                        f"geometric state: its initial-state builder {raised_text(error)}"
                                        ) from error
    return None


def _plan_outputs(space, states: list, kept: list) -> tuple[list[str], list[str]]:
    """Give each package with a plan-output hook the solved plan; collect what they wrote.

    Returns (lines, errors).  A hook that fails -- a file it cannot write (a missing or full
    disk, a folder where a file should be), a bug, sys.exit() -- gives an error message
    naming the option and the file instead of losing the plan that was found.
    """
    from tamp.attachment import PlanStep, SolvedPlan
    from tamp.geometric import PASSED_THROUGH, raised_text

    steps = tuple(PlanStep(op.schema, op.args, states[k + 1].index if states[k + 1].index >= 0 else None,
                           states[k + 1].witness, states[k + 1].geometry) for k, op in kept)
    plan = SolvedPlan(space.context, states[0].geometry, steps)
    options = space.context.options
    lines: list[str] = []
    errors: list[str] = []
    for package in space.bindings.packages:
        if package.plan_output_hook is None:
            continue
        try:
            lines.extend(package.plan_output_hook(plan))
        except PASSED_THROUGH:
            raise
        except OSError as error:
            errors.append(f"{_output_option(error.filename, options)}: not written: "
                          f"{error.strerror or error}" + (f": {error.filename}" if error.filename else "")
                          + f" (attachment package {package.name})")
        except BaseException as error:
            errors.append(f"{_output_option(None, options)}: not written: the plan-output hook of attachment "
                          f"package {package.name} {raised_text(error)}")
    return lines, errors


def _output_option(filename: Any, options: dict[str, str]) -> str:
    """``--program FILE`` or ``--render DIR``: the option a failed file belongs to (both if unclear)."""
    given = [(name, options[name]) for name in ("program", "render") if options.get(name)]
    if filename is not None:
        target = Path(str(filename)).absolute()
        for name, value in given:
            path = Path(value).absolute()
            # the file itself, a temporary file beside it (prog.py.partial), a file in the folder,
            # or a folder on the way to it
            if str(target).startswith(str(path)) or target in path.parents:
                return f"--{name} {value}"
    return " and ".join(f"--{name} {value}" for name, value in given) or "plan outputs"


def _checker_predicates(bindings) -> list[str]:
    return [p for p, a in bindings.attachments.items() if a.kind == "checker"]


def _table1_columns(space, stats: SearchStatistics, statistics: dict[str, Any], acts: int | None) -> dict[str, Any]:
    geo = space.statistics
    resolution = " x ".join(str(space._resolution(space.bindings.attachments[p], p))
                            for p in _checker_predicates(space.bindings))
    return {
        "time": statistics["total_time"], "plans": geo.partial_plans, "sym_bt": stats.backtracks,
        "acts": acts, "attachment_time": round(geo.attachment_time, 6), "conf": geo.configurations,
        "fail_conf": geo.failed_configurations, "conf_bt": geo.backtrack_configurations,
        "fail_conf_bt": geo.backtrack_failures, "geometric_backtracks": geo.geometric_backtracks,
        "resolution": resolution, "backtracking": space.backtracking,
        "geometric_backtracking": space.backtracking != "off",
        "cache_hits": geo.cache_hits, "nogood_hits": geo.nogood_hits, "backjumps": geo.backjumps,
        "episodes_cut": geo.episodes_cut, "passes": geo.passes,
        "deferred_completed": geo.deferred_completed, "deferred_failed": geo.deferred_failed,
    }


NON_FINITE = {"nan": "NaN", "inf": "Infinity", "-inf": "-Infinity"}  # how JSON output spells them


def to_jsonable(value: Any) -> Any:
    """Witnesses as strict JSON data: dataclasses, tuples, numpy arrays and mappings become plain data.

    JSON has no NaN or infinity: a non-finite float becomes the string ``"NaN"``,
    ``"Infinity"`` or ``"-Infinity"`` (``NON_FINITE``), so the output always parses.
    """
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else NON_FINITE[repr(float(value))]
    # dataclasses.is_dataclass's test, without importing dataclasses when no value is one.
    if not isinstance(value, type) and hasattr(type(value), "__dataclass_fields__"):
        import dataclasses

        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [to_jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return to_jsonable(value.tolist())
    return repr(value)


def json_text(value: Any, indent: int | None = 2) -> str:
    """``value`` as strict JSON (``to_jsonable``, then ``allow_nan=False``): never a bare NaN."""
    import json

    return json.dumps(to_jsonable(value), indent=indent, allow_nan=False)
