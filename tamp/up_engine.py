"""This planner as a unified-planning one-shot engine: ``OneshotPlanner(name="tamp")``.

The engine hands UP's problem to ``tamp.planner.solve`` as PDDL written by UP's own
``PDDLWriter``: the planner's input is PDDL files, and the writer's name table
(``get_item_named``) maps the plan back to UP's actions and objects even where it had to
rename something.  The planner runs in this process, so there is no start-up cost per
call, and ``timeout`` becomes the planner's wall-clock limit.

Registration with UP's factory is in ``tamp/__init__.py`` (it must not import UP).
"""

from __future__ import annotations

import tempfile
import time
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import unified_planning as up
from unified_planning.engines import Credits, Engine, LogLevel, LogMessage, PlanGenerationResult
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.engines.mixins import OneshotPlannerMixin
from unified_planning.engines.mixins.oneshot_planner import OptimalityGuarantee
from unified_planning.model import ProblemKind
from unified_planning.model.problem_kind_versioning import LATEST_PROBLEM_KIND_VERSION

ENGINE_NAME = "tamp"
# A* with these heuristics returns cost-optimal plans (see ``tamp.heuristics``).
ADMISSIBLE_HEURISTICS = frozenset({"hmax", "blind"})

CREDITS = Credits(
    name="tamp",
    author="the tamp-planner authors",
    contact="see the project README",
    website="see the project README",
    license="MIT",
    short_description="Forward-search PDDL planner (lazy GBFS with hFF by default).",
    long_description="Grounds with the Fast Downward translator and searches in Python; "
                     "its search can consult Python semantic attachments.",
)


class TampEngine(Engine, OneshotPlannerMixin):
    """Options (``params=`` of ``OneshotPlanner``): ``search``, ``heuristic``, ``weight``.

    The defaults are those of ``tamp solve``.
    """

    def __init__(self, search: str | None = None, heuristic: str | None = None,
                 weight: float = 2.0, **unknown: Any) -> None:
        from tamp.heuristics import HEURISTICS
        from tamp.planner import DEFAULT_HEURISTIC, DEFAULT_SEARCH
        from tamp.search import ENGINES

        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        if unknown:
            raise up.exceptions.UPUsageError(
                f"tamp engine: unknown option(s) {', '.join(sorted(unknown))}; "
                f"it takes search, heuristic and weight")
        self._search = search or DEFAULT_SEARCH
        self._heuristic = heuristic or DEFAULT_HEURISTIC
        self._weight = float(weight)
        if self._search not in ENGINES:
            raise up.exceptions.UPUsageError(
                f"tamp engine: unknown search '{self._search}'; choose one of {', '.join(ENGINES)}")
        if self._heuristic not in HEURISTICS:
            raise up.exceptions.UPUsageError(
                f"tamp engine: unknown heuristic '{self._heuristic}'; choose one of {', '.join(HEURISTICS)}")

    @property
    def name(self) -> str:
        return ENGINE_NAME

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits:
        return CREDITS

    @staticmethod
    def supported_kind() -> ProblemKind:
        """What the Fast Downward translator front end and our grounding handle.

        Classical PDDL with ADL conditions, conditional and universal effects, and action
        costs that are integers or static functions from the initial state.  Not numeric
        fluents, durative actions, object fluents, derived predicates or trajectory
        constraints: the planner rejects those requirements.

        REAL_NUMBERS_IN_ACTIONS_COST is declared because UP's PDDL reader types every
        PDDL function as real, so any cost read from a PDDL file has that feature; a
        cost that is not a whole number is refused when the planner parses the written
        PDDL, and ``solve`` then returns UNSUPPORTED_PROBLEM.  UNDEFINED_INITIAL_NUMERIC:
        IPC cost domains define costs only where they exist (roads that are there); as in
        PDDL and Fast Downward, an action whose cost is undefined is never applicable.
        """
        kind = ProblemKind(version=LATEST_PROBLEM_KIND_VERSION)
        kind.set_problem_class("ACTION_BASED")
        kind.set_typing("FLAT_TYPING")
        kind.set_typing("HIERARCHICAL_TYPING")
        for condition in ("NEGATIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS", "EQUALITIES",
                          "EXISTENTIAL_CONDITIONS", "UNIVERSAL_CONDITIONS"):
            kind.set_conditions_kind(condition)
        kind.set_effects_kind("CONDITIONAL_EFFECTS")
        kind.set_effects_kind("FORALL_EFFECTS")
        kind.set_quality_metrics("ACTIONS_COST")
        kind.set_quality_metrics("PLAN_LENGTH")
        kind.set_actions_cost_kind("STATIC_FLUENTS_IN_ACTIONS_COST")
        kind.set_actions_cost_kind("INT_NUMBERS_IN_ACTIONS_COST")
        kind.set_actions_cost_kind("REAL_NUMBERS_IN_ACTIONS_COST")
        kind.set_initial_state("UNDEFINED_INITIAL_NUMERIC")
        return kind

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return problem_kind <= TampEngine.supported_kind()

    @staticmethod
    def satisfies(optimality_guarantee: OptimalityGuarantee) -> bool:
        # The default configuration (lazy GBFS) is satisficing; A* with hmax is optimal but
        # this is asked of the class, before any options are known.
        return optimality_guarantee == OptimalityGuarantee.SATISFICING

    def _solve(self, problem: "up.model.AbstractProblem",
               heuristic: Callable[["up.model.state.State"], float | None] | None = None,
               timeout: float | None = None,
               output_stream: IO[str] | None = None) -> PlanGenerationResult:
        from unified_planning.io import PDDLWriter

        from tamp.planner import solve
        from tamp.sexpr import InputError

        assert isinstance(problem, up.model.Problem)
        if heuristic is not None:
            warnings.warn("the tamp engine uses its own heuristics; the given heuristic is ignored")
        start = time.perf_counter()
        writer = PDDLWriter(problem)
        with tempfile.TemporaryDirectory(prefix="tamp-up-") as folder:
            domain_path = Path(folder, "domain.pddl")
            problem_path = Path(folder, "problem.pddl")
            writer.write_domain(str(domain_path))
            writer.write_problem(str(problem_path))
            remaining = None if timeout is None else max(0.0, timeout - (time.perf_counter() - start))
            progress = None if output_stream is None else _line_writer(output_stream)
            try:
                result = solve(domain_path, problem_path, search=self._search, heuristic=self._heuristic,
                               time_limit=remaining, weight=self._weight, progress=progress)
            except InputError as error:
                # The writer's PDDL is something our front end cannot take (e.g. a feature
                # that slipped past supports() when checks are skipped).
                return PlanGenerationResult(Status.UNSUPPORTED_PROBLEM, None, self.name,
                                            log_messages=[LogMessage(LogLevel.ERROR, str(error))])
            except Exception:  # a bug in the planner: UP callers expect a result, keep the traceback in it
                return PlanGenerationResult(Status.INTERNAL_ERROR, None, self.name,
                                            log_messages=[LogMessage(LogLevel.ERROR, traceback.format_exc())])
        metrics = {key: str(value) for key, value in result.statistics.items()}
        if result.status == "solved":
            plan = _up_plan(problem, writer, result.plan)
            status = Status.SOLVED_OPTIMALLY if self._is_optimal_configuration() else Status.SOLVED_SATISFICING
            return PlanGenerationResult(status, plan, self.name, metrics=metrics)
        status = Status.UNSOLVABLE_PROVEN if result.status == "unsolvable" else Status.TIMEOUT
        return PlanGenerationResult(status, None, self.name, metrics=metrics)

    def _is_optimal_configuration(self) -> bool:
        return self._search == "astar" and self._heuristic in ADMISSIBLE_HEURISTICS


def _up_plan(problem: "up.model.Problem", writer: Any, steps: list[tuple[str, ...]]) -> "up.plans.SequentialPlan":
    """Our ``("action", "arg", ...)`` steps -> UP action instances, through the writer's renamings."""
    instances = []
    for name, *arguments in steps:
        action = writer.get_item_named(name)
        objects = [writer.get_item_named(argument) for argument in arguments]
        instances.append(up.plans.ActionInstance(action, objects))
    return up.plans.SequentialPlan(instances, environment=problem.environment)


def _line_writer(stream: IO[str]) -> Callable[[str], None]:
    def write(line: str) -> None:
        stream.write(line + "\n")
    return write


__all__ = ["TampEngine", "ENGINE_NAME"]
