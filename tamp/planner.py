"""The planner's front door: files in, plan and statistics out.

``solve`` is what the command line, the unified-planning engine and ``tamp compare`` call.
It never prints; the caller decides how to show the result.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tamp.search.base import (SOLVED, TIMEOUT, UNSOLVABLE, Deadline, SearchResult, SearchStatistics,
                              SearchTimeout)

DEFAULT_SEARCH = "lazy-gbfs"
BUILT_IN_OPTIONS = {"scene", "render", "program"}  # set by --scene, --render, --program
HYBRID_SEARCH = "dfs"
DEFAULT_HEURISTIC = "hff"

__all__ = ["PlanResult", "solve", "SOLVED", "UNSOLVABLE", "TIMEOUT", "DEFAULT_SEARCH", "DEFAULT_HEURISTIC"]


@dataclass
class PlanResult:
    status: str
    plan: list[tuple[str, ...]] = field(default_factory=list)  # (action, arg, ...) per step
    cost: int | None = None
    statistics: dict[str, Any] = field(default_factory=dict)
    search_result: SearchResult | None = None
    details: list[dict[str, Any]] = field(default_factory=list)  # per step: cursor index and witness (hybrid)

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


def solve(domain: str | Path, problem: str | Path, search: str | None = None,
          heuristic: str = DEFAULT_HEURISTIC, time_limit: float | None = None,
          weight: float = 2.0, progress: "Callable[[str], None] | None" = None,
          attachments: tuple[str, ...] = (), resolutions: dict[str, int] | None = None,
          geometric_backtracking: bool = True, options: dict[str, str] | None = None,
          trace: bool = False, backtracking: str | None = None, deepen_resolution: bool = False) -> PlanResult:
    """Load, ground and search.  Raises ``tamp.sexpr.InputError`` on bad input or options.

    ``search`` None picks the default: lazy GBFS for classical tasks, depth-first search
    (the seed paper's progressive search) for tasks with attachments.  ``backtracking``
    names the geometric backtracker (``tamp.backtracking``; default informed);
    ``geometric_backtracking=False`` is the older spelling of ``backtracking="off"``.
    ``deepen_resolution`` (``--resolution auto``) starts with one sample per checker and
    doubles them after each search without a plan, up to ``resolutions``.
    """
    from tamp.backtracking import BACKTRACKERS, DEFAULT_BACKTRACKING
    from tamp.grounding import GOAL_ACTION
    from tamp.heuristics import HEURISTICS, make_heuristic
    from tamp.loading import load
    from tamp.search import ENGINES, run_engine
    from tamp.sexpr import InputError

    if search is not None and search not in ENGINES:
        raise InputError(f"unknown search '{search}'; choose one of {', '.join(ENGINES)}")
    backtracking = backtracking or (DEFAULT_BACKTRACKING if geometric_backtracking else "off")
    if backtracking not in BACKTRACKERS:
        raise InputError(f"unknown backtracking '{backtracking}'; choose one of {', '.join(BACKTRACKERS)}")
    if heuristic not in HEURISTICS:
        raise InputError(f"unknown heuristic '{heuristic}'; choose one of {', '.join(HEURISTICS)}")
    start = time.perf_counter()
    loaded = load(domain, problem, attachments)
    task = loaded.task
    hybrid = loaded.bindings is not None
    search = search or (HYBRID_SEARCH if hybrid else DEFAULT_SEARCH)
    search_start = time.perf_counter()
    if not hybrid and set(options or {}) - {"scene"}:
        raise InputError(f"--{sorted(set(options or {}) - {'scene'})[0]} was given but the domain declares no "
                         f"external predicates (no (:modules ...) section)")
    if not hybrid and (resolutions or attachments or deepen_resolution):
        option = "--resolution" if resolutions or deepen_resolution else "--attachments"
        raise InputError(f"{option} was given but the domain declares no external predicates "
                         f"(no (:modules ...) section)")
    if hybrid:
        space = _hybrid_space(loaded, Path(domain), Path(problem), resolutions or {}, backtracking,
                              options or {}, trace, deepen_resolution)
    else:
        from tamp.classical import ClassicalSpace
        space = ClassicalSpace(task)
    setup_end = time.perf_counter()  # the initial (geometric) state is built: planning starts
    estimator = make_heuristic(heuristic, task)
    # The limit is for the whole run: loading, grounding and building the geometric state count.
    remaining = None if time_limit is None else max(0.0, time_limit - (time.perf_counter() - start))
    stats = SearchStatistics()

    def report(elapsed: float) -> None:
        progress(f"[{elapsed:7.1f} s] {stats.expansions} expanded, {stats.evaluations} evaluated, "
                 f"{stats.generations} generated")

    deadline = Deadline(remaining, progress=report if progress is not None else None)
    if hybrid:
        space.calls.deadline = deadline
    try:
        result = run_engine(search, space, estimator, deadline, stats, weight)
        # A hybrid search may be run again with more effort (tamp.hybrid.HybridSpace.deepen).
        while result.status == UNSOLVABLE and hybrid and space.deepen():
            result = run_engine(search, space, estimator, deadline, stats, weight)
    except SearchTimeout:
        result = SearchResult(TIMEOUT, statistics=stats)
    end = time.perf_counter()
    kept = [(k, op) for k, op in enumerate(result.plan) if op.schema != GOAL_ACTION]
    steps = [(op.schema, *op.args) for _, op in kept]
    solved = result.status == SOLVED
    statistics: dict[str, Any] = {
        "search": search, "heuristic": heuristic,
        "parse_time": round(loaded.times.parse, 6), "ground_time": round(loaded.times.ground, 6),
        "search_time": round(end - search_start, 6), "total_time": round(end - start, 6),
        "facts": len(task.facts), "operators": len(task.operators),
        **asdict(stats),
        "plan_length": len(steps) if solved else None,
        "plan_cost": result.cost if solved else None,
        "unit_cost": not task.has_action_costs,
    }
    details: list[dict[str, Any]] = []
    if hybrid:
        statistics["geometry"] = _table1_columns(space, stats, statistics, len(steps) if solved else None)
        statistics["geometry"]["setup_time"] = round(setup_end - search_start, 6)
        statistics["geometry"]["planning_time"] = round(end - setup_end, 6)
        if solved:
            for k, op in kept:
                state = result.states[k + 1]
                details.append({"action": "(" + " ".join((op.schema, *op.args)) + ")",
                                "cursor_index": state.index if state.index >= 0 else None,
                                "witness": to_jsonable(state.witness)})
        if trace:
            statistics["trace"] = [asdict(event) for event in space.trace or []]
        if solved:
            statistics["outputs"] = _plan_outputs(space, result.states, kept)
    return PlanResult(result.status, steps, result.cost if solved else None, statistics, result, details)


def _hybrid_space(loaded, domain: Path, problem: Path, resolutions: dict[str, int], backtracking: str,
                  options: dict[str, str], trace: bool, deepen_resolution: bool):
    from tamp.attachment import ProblemContext
    from tamp.backtracking import make_backtracker
    from tamp.hybrid import HybridSpace
    from tamp.sexpr import InputError

    bindings = loaded.bindings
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
    context = ProblemContext(domain, problem, loaded.objects, loaded.init_atoms, loaded.goal_atoms, options)
    geometry = None
    for package in bindings.packages:
        if package.initial_state_builder is not None:
            try:
                geometry = package.initial_state_builder(context)
            except InputError:
                raise
            except Exception as error:
                raise InputError(f"attachment package {package.name} could not build the initial geometric "
                                 f"state: {type(error).__name__}: {error}") from error
            break
    return HybridSpace(loaded.task, bindings, geometry, resolutions, make_backtracker(backtracking), trace, context,
                       deepen_resolution)


def _plan_outputs(space, states: list, kept: list) -> list[str]:
    """Give each package with a plan-output hook the solved plan; collect what they wrote."""
    from tamp.attachment import PlanStep, SolvedPlan

    steps = tuple(PlanStep(op.schema, op.args, states[k + 1].index if states[k + 1].index >= 0 else None,
                           states[k + 1].witness, states[k + 1].geometry) for k, op in kept)
    plan = SolvedPlan(space.context, states[0].geometry, steps)
    lines: list[str] = []
    for package in space.bindings.packages:
        if package.plan_output_hook is not None:
            lines.extend(package.plan_output_hook(plan))
    return lines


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


def to_jsonable(value: Any) -> Any:
    """Witnesses as JSON: dataclasses, tuples, numpy arrays and mappings become plain data."""
    import dataclasses

    if value is None or isinstance(value, bool | int | float | str):
        return value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [to_jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return repr(value)
