"""Refine one given symbolic plan with the attachments, and nothing else.

This is the task-first way of planning that the seed paper argues against: a plan made
without geometry (every external precondition taken as true) is followed step by step,
each step realised by the attachments with geometric backtracking over the earlier steps,
and never replaced by another plan.  It ends refined, or failed at the first step that no
geometric choice makes possible.  The planner core offers it so that an experiment can
compare it with the integrated search; which planner made the plan is not its concern.

``symbolic_task`` gives that plan's task: the domain and problem as PDDL text with every
atom of an external predicate left out and the observed fluents' initial atoms as the
scene has them (``tamp.observation``), so that any classical planner can read it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tamp.search.base import Deadline, SearchTimeout

REFINED = "refined"
FAILED = "failed"
REFINEMENT_TIMEOUT = "timeout"


@dataclass
class Refinement:
    status: str  # REFINED, FAILED or REFINEMENT_TIMEOUT
    steps: int  # how many of the plan's steps were realised
    failed_step: int | None = None  # 1-based; len(plan) + 1 when only the goal's own checks failed
    failed_action: str = ""
    reason: str = ""
    geometry: dict[str, Any] = field(default_factory=dict)  # the checker counters, as tamp solve reports them
    time: float = 0.0


def symbolic_task(domain: str | Path, problem: str | Path, options: dict[str, str] | None = None) -> tuple[str, str]:
    """The task without its external atoms (module docstring), as (domain text, problem text)."""
    from tamp.attachment import OBSERVER
    from tamp.modules import split_modules
    from tamp.pddl_cleanup import up_readable_text
    from tamp.sexpr import parse_file
    from tamp.validation import with_initial_atoms

    domain_block = parse_file(str(domain))
    external = frozenset(declaration.predicate for declaration in split_modules(domain_block)[1]
                         if declaration.kind != OBSERVER)
    _, _, observed = hybrid_setup(domain, problem, options or {})
    problem_block = parse_file(str(problem))
    if observed:
        problem_block = with_initial_atoms(problem_block, {name: tuple(sorted(atoms))
                                                           for name, atoms in observed.items()})
    return up_readable_text(domain_block, external), up_readable_text(problem_block, external)


def hybrid_setup(domain: str | Path, problem: str | Path, options: dict[str, str],
                 resolutions: dict[str, int] | None = None, backtracking: str | None = None):
    """The loaded task, its hybrid search space and the observed initial atoms (or None)."""
    from tamp.backtracking import DEFAULT_BACKTRACKING
    from tamp.loading import load
    from tamp.planner import hybrid_space, init_observer
    from tamp.sexpr import InputError

    prepared: dict[str, Any] = {}
    observe = init_observer(prepared, Path(domain), Path(problem), resolutions or {}, options)
    loaded = load(domain, problem, (), before_grounding=observe)
    if loaded.bindings is None:
        raise InputError("the domain declares no external predicates (no (:modules ...) section): "
                         "there is no geometry to refine a plan with")
    space = hybrid_space(loaded, Path(domain), Path(problem), resolutions or {},
                         backtracking or DEFAULT_BACKTRACKING, options, False, False, prepared)
    return loaded, space, prepared.get("observed")


def refine(domain: str | Path, problem: str | Path, plan: list[tuple[str, ...]],
           options: dict[str, str] | None = None, resolutions: dict[str, int] | None = None,
           backtracking: str | None = None, time_limit: float | None = None) -> Refinement:
    """Realise ``plan`` (steps ``("action", "arg", ...)``) step by step (module docstring)."""
    start = time.perf_counter()
    loaded, space, _ = hybrid_setup(domain, problem, options or {}, resolutions, backtracking)
    space.calls.deadline = Deadline(None if time_limit is None else max(0.0, time_limit - (time.perf_counter() - start)))
    by_name = {operator.name.lower(): operator for operator in loaded.task.operators}
    state = space.initial()
    realised: list[int] = [0]  # steps realised so far, for a run cut short by the time limit
    try:
        result = _follow(space, loaded.task, by_name, plan, state, realised)
    except SearchTimeout:
        result = Refinement(REFINEMENT_TIMEOUT, realised[0], reason="time limit")
    statistics = space.calls.statistics
    result.geometry = {"conf": statistics.configurations, "fail_conf": statistics.failed_configurations,
                       "conf_bt": statistics.backtrack_configurations, "fail_conf_bt": statistics.backtrack_failures,
                       "geometric_backtracks": statistics.geometric_backtracks}
    result.time = round(time.perf_counter() - start, 4)
    return result


def _follow(space, task, by_name: dict, plan: list[tuple[str, ...]], state, realised: list[int]) -> Refinement:
    for number, step in enumerate(plan, start=1):
        name = "(" + " ".join(step).lower() + ")"
        operator = by_name.get(name)
        if operator is None or not operator.applicable(state.symbolic):
            return Refinement(FAILED, number - 1, number, name,
                              "not an action of the task" if operator is None else "not applicable")
        child = space.realize(state, operator, operator.apply(state.symbolic))
        if child is None:
            return Refinement(FAILED, number - 1, number, name, "no geometric choice realises it")
        state = child
        realised[0] = number
    if not space.is_goal(state):
        reason = "the goal does not hold" if not task.is_goal(state.symbolic) else "the goal's geometric checks fail"
        return Refinement(FAILED, len(plan), len(plan) + 1, "(goal)", reason)
    return Refinement(REFINED, len(plan))
