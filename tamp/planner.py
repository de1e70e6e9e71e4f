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
DEFAULT_HEURISTIC = "hff"

__all__ = ["PlanResult", "solve", "SOLVED", "UNSOLVABLE", "TIMEOUT", "DEFAULT_SEARCH", "DEFAULT_HEURISTIC"]


@dataclass
class PlanResult:
    status: str
    plan: list[tuple[str, ...]] = field(default_factory=list)  # (action, arg, ...) per step
    cost: int | None = None
    statistics: dict[str, Any] = field(default_factory=dict)
    search_result: SearchResult | None = None

    def plan_lines(self) -> list[str]:
        return ["(" + " ".join(step) + ")" for step in self.plan]

    def ipc_text(self) -> str:
        lines = self.plan_lines()
        unit = all(True for _ in lines) and self.statistics.get("unit_cost", True)
        lines.append(f"; cost = {self.cost} ({'unit cost' if unit else 'general cost'})")
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict[str, Any]:
        return {"status": self.status, "plan": self.plan_lines(), "cost": self.cost,
                "statistics": self.statistics}


def solve(domain: str | Path, problem: str | Path, search: str = DEFAULT_SEARCH,
          heuristic: str = DEFAULT_HEURISTIC, time_limit: float | None = None,
          weight: float = 2.0, progress: "Callable[[str], None] | None" = None) -> PlanResult:
    """Load, ground and search.  Raises ``tamp.sexpr.InputError`` on bad input or options."""
    from tamp.classical import ClassicalSpace
    from tamp.grounding import GOAL_ACTION
    from tamp.heuristics import HEURISTICS, make_heuristic
    from tamp.loading import load
    from tamp.search import ENGINES, run_engine
    from tamp.sexpr import InputError

    if search not in ENGINES:
        raise InputError(f"unknown search '{search}'; choose one of {', '.join(ENGINES)}")
    if heuristic not in HEURISTICS:
        raise InputError(f"unknown heuristic '{heuristic}'; choose one of {', '.join(HEURISTICS)}")
    start = time.perf_counter()
    loaded = load(domain, problem)
    task = loaded.task
    search_start = time.perf_counter()
    space = ClassicalSpace(task)
    estimator = make_heuristic(heuristic, task)
    remaining = None if time_limit is None else max(0.0, time_limit - (search_start - start))
    stats = SearchStatistics()
    report = None
    if progress is not None:
        def report(elapsed: float) -> None:
            progress(f"[{elapsed:7.1f} s] {stats.expansions} expanded, {stats.evaluations} evaluated, "
                     f"{stats.generations} generated")
    try:
        result = run_engine(search, space, estimator, Deadline(remaining, progress=report), stats, weight)
    except SearchTimeout:
        result = SearchResult(TIMEOUT, statistics=stats)
    end = time.perf_counter()
    steps = [(op.schema, *op.args) for op in result.plan if op.schema != GOAL_ACTION]
    statistics: dict[str, Any] = {
        "search": search, "heuristic": heuristic,
        "parse_time": round(loaded.times.parse, 6), "ground_time": round(loaded.times.ground, 6),
        "search_time": round(end - search_start, 6), "total_time": round(end - start, 6),
        "facts": len(task.facts), "operators": len(task.operators),
        **asdict(stats),
        "plan_length": len(steps) if result.status == SOLVED else None,
        "plan_cost": result.cost if result.status == SOLVED else None,
        "unit_cost": not task.has_action_costs,
    }
    return PlanResult(result.status, steps, result.cost if result.status == SOLVED else None,
                      statistics, result)
