"""Hybrid states and their successors: symbolic facts plus a geometric state from attachments.

A successor is made in two steps (see ``tamp.search.base.Space``).  ``candidates`` is the
symbolic part only.  ``realize`` runs the action's condition checkers on the parent's
geometric state with cursor index 0, 1, ... up to the action's resolution; the first
witness found goes to the effect appliers, which give the child's geometric state.  When
no index works, the space's *backtracker* (a strategy chosen by name, see
``tamp.backtracking``) revisits the choices made along the parent's action sequence before
the action is given up.  The same happens when a state satisfies the symbolic goal but the
goal's own checkers fail: the backtracker may find other choices along the sequence that
satisfy them.
"""

from __future__ import annotations

import copy
from typing import Any, Protocol

from tamp.attachment import CHECKER
from tamp.binding import Bindings
from tamp.geometric import (AttachmentFailure, CheckerCall, EffectCall, Failure, GeometricCalls,
                            GeometricStatistics, HybridState, StepGeometry, Success, TraceEvent,
                            check_hashable, entity_mapper, search_key)
from tamp.successors import SuccessorGenerator
from tamp.task import Operator, Task

__all__ = ["AttachmentFailure", "Backtracker", "Failure", "GeometricStatistics", "HybridSpace", "HybridState",
           "TraceEvent", "depth"]


class Backtracker(Protocol):
    """Revisits geometric choices along one action sequence (``tamp.backtracking`` has them)."""

    name: str
    memoise: bool  # whether checker answers are memoised for it
    orders_values: bool  # whether a checker's samples are tried in its preferred order

    def backtrack(self, space: "HybridSpace", parent: HybridState, operator: Operator,
                  symbolic: int) -> HybridState | None: ...

    def fix_goal(self, space: "HybridSpace", state: HybridState) -> HybridState | None: ...


class HybridSpace:
    key_is_symbolic = False

    def __init__(self, task: Task, bindings: Bindings, initial_geometry: Any, resolutions: dict[str, int],
                 backtracker: Backtracker | None = None, trace: bool = False, context: Any = None,
                 deepen_resolution: bool = False) -> None:
        """``deepen_resolution``: iterative resolution deepening (``--resolution auto``).

        The searches start with one sample per checker and double the samples after each
        search without a plan, up to ``resolutions`` (or the attachments' defaults).  Sample i
        is the same point whatever the resolution, so memoised answers carry over.
        """
        self.task = task
        self.context = context
        self.bindings = bindings
        self.backtracker = backtracker
        self.generator = SuccessorGenerator(task.operators)
        self.calls = GeometricCalls(memoise=bool(backtracker and backtracker.memoise), trace=trace)
        self.maxima = resolutions
        self.level: int | None = 0 if deepen_resolution else None  # samples are 2 ** level, capped
        self._build_geometry()
        check_hashable(initial_geometry, "the initial-state builder")
        self.initial_state = HybridState(task.init, initial_geometry)
        # The entities that the failures of the last `realize` blamed (`blamed_entities`).
        self.last_blamed: frozenset[str] = frozenset()
        # Why the last `deepen` asked for another search (progress messages), and how many
        # episodes had been cut before the pass it ended.
        self.deepened_because = ""
        self._cut_before_pass = 0

    def _build_geometry(self) -> None:
        self.geometry_of = [self._operator_geometry(op) for op in self.task.operators]
        self.goal_geometry = StepGeometry("the goal", tuple(
            CheckerCall(call.attachment, call.arguments(()), self._resolution(call.attachment, call.predicate))
            for call in self.bindings.goal), ())

    @property
    def statistics(self) -> GeometricStatistics:
        return self.calls.statistics

    @property
    def trace(self) -> list[TraceEvent] | None:
        return self.calls.trace

    @property
    def backtracking(self) -> str:
        """The backtracker's name ("off" without one)."""
        return self.backtracker.name if self.backtracker is not None else "off"

    def deepen(self) -> bool:
        """Prepare another search after one without a plan; False when its verdict is final.

        First a cut backtracking episode gets a larger budget; then, with ``--resolution
        auto``, the resolutions double until they reach their maxima.
        """
        cut = self.statistics.episodes_cut - self._cut_before_pass
        self._cut_before_pass = self.statistics.episodes_cut
        deepen = getattr(self.backtracker, "deepen", None)
        if deepen is not None and deepen():
            self.deepened_because = f"{cut} backtracking episodes stopped at their budget"
            self.statistics.passes += 1
            return True
        if self.level is not None and self._below_maxima():
            self.level += 1
            self._build_geometry()
            self.deepened_because = "the resolution was below its maximum"
            self.statistics.passes += 1
            return True
        return False

    def effort(self) -> str:
        """The effort the next search makes, for progress messages: the backtracking budget
        and the checkers' resolutions."""
        budget = getattr(self.backtracker, "budget", None)
        parts = [] if budget is None else [f"a backtracking budget of {budget}"]
        resolutions = sorted({self._resolution(attachment, predicate)
                              for predicate, attachment in self.bindings.attachments.items()
                              if attachment.kind == CHECKER})
        if resolutions:
            parts.append("resolution " + "/".join(str(r) for r in resolutions))
        return ", ".join(parts) or "the same effort"

    def _below_maxima(self) -> bool:
        return any(2 ** self.level < self._maximum(attachment, predicate)
                   for predicate, attachment in self.bindings.attachments.items() if attachment.kind == CHECKER)

    def _maximum(self, attachment, predicate: str) -> int:
        return self.maxima.get(predicate, attachment.resolution)

    def spec_of(self, operator: Operator) -> StepGeometry:
        return self.geometry_of[operator.index]

    def _resolution(self, attachment, predicate: str) -> int:
        maximum = self._maximum(attachment, predicate)
        return maximum if self.level is None else min(maximum, 2 ** self.level)

    def _operator_geometry(self, operator: Operator) -> StepGeometry:
        checkers = tuple(CheckerCall(call.attachment, call.arguments(operator.args),
                                     self._resolution(call.attachment, call.predicate))
                         for call in self.bindings.checkers.get(operator.schema, ()))
        effects = tuple(EffectCall(call.attachment, call.arguments(operator.args))
                        for call in self.bindings.effects.get(operator.schema, ()))
        return StepGeometry(operator.name, checkers, effects)

    def for_task(self, task: Task) -> "HybridSpace":
        """This space with another task over the same facts and operator indices (a goal
        alternative of ``tamp.search.alternatives``): the geometry, the memo, the
        backtracker and the initial state are shared, so answers found in one serve both."""
        view = copy.copy(self)
        view.task = task
        view.generator = SuccessorGenerator(task.operators)
        return view

    # --- the Space interface -------------------------------------------------------------
    def initial(self) -> HybridState:
        return self.initial_state

    def candidates(self, state: HybridState) -> list[tuple[Operator, int]]:
        symbolic = state.symbolic
        return [(op, op.apply(symbolic)) for op in self.generator.applicable(symbolic)]

    def realize(self, parent: HybridState, operator: Operator, symbolic: int) -> HybridState | None:
        spec = self.geometry_of[operator.index]
        step = depth(parent) + 1
        child = None
        indices = list(range(spec.resolution))
        if self.backtracker is not None and self.backtracker.orders_values:
            indices = self.calls.preferred(spec, parent.geometry, indices)
        blamed: set[str] = set()
        for index in indices:
            outcome = self.calls.attempt(spec, parent.geometry, index, step, backtracking=False)
            if isinstance(outcome, Success):
                child = HybridState(symbolic, self.calls.apply(spec, parent.geometry, outcome.witness),
                                    parent, operator, index if spec.checkers else -1, outcome.witness)
                break
            if outcome.culprits is not None:
                blamed |= outcome.culprits
        self.last_blamed = frozenset(blamed)
        if child is None:
            if self.backtracker is None or not spec.checkers:
                return None
            child = self.backtracker.backtrack(self, parent, operator, symbolic)
            if child is None:
                return None
        if self.goal_geometry.checkers and self.backtracker is not None and self.task.is_goal(child.symbolic) \
                and not self.goal_holds(child):
            fixed = self.backtracker.fix_goal(self, child)
            if fixed is not None:
                child = fixed
        self.statistics.partial_plans += 1
        return child

    def blamed_entities(self, state: HybridState, operator: Operator) -> frozenset[str]:
        """The entities that the failures of ``operator``'s last realisation in ``state``
        blamed, other than those its own arguments stand for (`tamp.search.dfs` acts on
        them); none where the geometric state does not map objects to entities
        (``entity_of``)."""
        entity_of = entity_mapper(state.geometry)
        if entity_of is None or not self.last_blamed:
            return frozenset()
        return self.last_blamed - {entity_of(arg) for arg in operator.args}

    def acts_on(self, state: HybridState, operator: Operator, entities: frozenset[str]) -> bool:
        """Whether one of ``operator``'s arguments stands for one of ``entities``."""
        entity_of = entity_mapper(state.geometry)
        return entity_of is not None and any(entity_of(arg) in entities for arg in operator.args)

    def goal_holds(self, state: HybridState) -> bool:
        """Whether every goal checker succeeds at some index in ``state`` (not counted)."""
        return isinstance(self.calls.goal_outcome(self.goal_geometry, state.geometry), Success)

    def is_goal(self, state: HybridState) -> bool:
        return self.task.is_goal(state.symbolic) and (not self.goal_geometry.checkers or self.goal_holds(state))

    @staticmethod
    def symbolic(state: HybridState) -> int:
        return state.symbolic

    @staticmethod
    def key(state: HybridState) -> tuple[int, Any]:
        """The facts and what of the geometry tells states apart (``search_key``)."""
        return state.symbolic, search_key(state.geometry)

    def plan_of(self, state: HybridState) -> tuple[list[Operator], list[HybridState]]:
        path = []
        node: HybridState | None = state
        while node is not None:
            path.append(node)
            node = node.parent
        path.reverse()
        return [n.operator for n in path[1:]], path


def depth(state: HybridState) -> int:
    count = 0
    while state.parent is not None:
        count += 1
        state = state.parent
    return count

