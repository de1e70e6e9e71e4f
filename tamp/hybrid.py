"""Hybrid states and their successors: symbolic facts plus a geometric state from attachments.

A successor is made in two steps (see ``tamp.search.base.Space``).  ``candidates`` is the
symbolic part only.  ``realize`` runs the action's condition checkers on the parent's
geometric state with cursor index 0, 1, ... up to the action's resolution; the first
witness found goes to the effect appliers, which give the child's geometric state.  When
no index works, geometric backtracking (``tamp.backtracking``) revisits the choices made
along the parent's action sequence before the action is given up.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from tamp.attachment import Attachment, ProblemContext
from tamp.binding import Bindings
from tamp.sampling import Cursor
from tamp.sexpr import InputError
from tamp.successors import SuccessorGenerator
from tamp.task import Operator, Task

FAILED = object()  # what an attempt returns when a checker says no


class AttachmentFailure(InputError):
    """An attachment raised: the run stops and says which call it was (never read as "false")."""


@dataclass(frozen=True, eq=False)
class HybridState:
    symbolic: int
    geometry: Any
    parent: "HybridState | None" = None
    operator: Operator | None = None
    index: int = -1  # the cursor index whose sample realised ``operator``; -1 without checkers
    witness: Any = None


@dataclass
class GeometricStatistics:
    """The geometric columns of the seed paper's Table 1 (same meanings as its caption)."""

    partial_plans: int = 0  # '#plans': partial plans (hybrid states) made
    configurations: int = 0  # '#conf': checker calls that found a configuration
    failed_configurations: int = 0  # '#fail conf': checker calls that failed
    backtrack_configurations: int = 0  # '#conf bt': of '#conf', made during geometric backtracking
    backtrack_failures: int = 0  # '#fail c bt': of '#fail conf', made during geometric backtracking
    geometric_backtracks: int = 0  # backtracking episodes started
    attachment_time: float = 0.0  # seconds spent inside attachments


@dataclass(frozen=True)
class TraceEvent:
    """One checker attempt: plan position (1 = first action), action, cursor index, outcome."""

    step: int
    action: str
    index: int
    success: bool
    backtracking: bool


@dataclass(frozen=True)
class OperatorGeometry:
    checkers: tuple[tuple[Attachment, tuple[str, ...], int], ...]  # (attachment, args, resolution)
    effects: tuple[tuple[Attachment, tuple[str, ...]], ...]
    resolution: int


class HybridSpace:
    key_is_symbolic = False

    def __init__(self, task: Task, bindings: Bindings, initial_geometry: Any,
                 resolutions: dict[str, int], backtracking: bool = True, trace: bool = False,
                 context: "ProblemContext | None" = None) -> None:
        self.task = task
        self.context = context
        self.bindings = bindings
        self.backtracking = backtracking
        self.generator = SuccessorGenerator(task.operators)
        self.statistics = GeometricStatistics()
        self.trace: list[TraceEvent] | None = [] if trace else None
        self.resolutions = resolutions
        self.geometry_of = [self._operator_geometry(op) for op in task.operators]
        self.goal_checks = [(call.attachment, call.arguments(()), self._resolution(call.attachment, call.predicate))
                            for call in bindings.goal]
        self.initial_state = HybridState(task.init, initial_geometry)

    def _resolution(self, attachment: Attachment, predicate: str) -> int:
        return self.resolutions.get(predicate, attachment.resolution)

    def _operator_geometry(self, operator: Operator) -> OperatorGeometry:
        checkers = tuple((call.attachment, call.arguments(operator.args),
                          self._resolution(call.attachment, call.predicate))
                         for call in self.bindings.checkers.get(operator.schema, ()))
        effects = tuple((call.attachment, call.arguments(operator.args))
                        for call in self.bindings.effects.get(operator.schema, ()))
        resolution = max((r for _, _, r in checkers), default=1)
        return OperatorGeometry(checkers, effects, resolution)

    # --- the Space interface -------------------------------------------------------------
    def initial(self) -> HybridState:
        return self.initial_state

    def candidates(self, state: HybridState) -> list[tuple[Operator, int]]:
        symbolic = state.symbolic
        return [(op, op.apply(symbolic)) for op in self.generator.applicable(symbolic)]

    def realize(self, parent: HybridState, operator: Operator, symbolic: int) -> HybridState | None:
        geometry = self.geometry_of[operator.index]
        step = _depth(parent) + 1
        for index in range(geometry.resolution):
            witness = self.attempt(operator, parent.geometry, index, step, backtracking=False)
            if witness is not FAILED:
                self.statistics.partial_plans += 1
                return HybridState(symbolic, self.apply(operator, parent.geometry, witness),
                                   parent, operator, index if geometry.checkers else -1, witness)
        if not self.backtracking or not geometry.checkers:
            return None
        from tamp.backtracking import backtrack
        child = backtrack(self, parent, operator, symbolic)
        if child is not None:
            self.statistics.partial_plans += 1
        return child

    def is_goal(self, state: HybridState) -> bool:
        if not self.task.is_goal(state.symbolic):
            return False
        for attachment, args, resolution in self.goal_checks:
            for index in range(resolution):
                if self._call_checker(attachment, state.geometry, args, Cursor(resolution, attachment.dimensions,
                                                                               index), "the goal") is not None:
                    break
            else:
                return False
        return True

    @staticmethod
    def symbolic(state: HybridState) -> int:
        return state.symbolic

    @staticmethod
    def key(state: HybridState) -> tuple[int, Any]:
        return state.symbolic, state.geometry

    def plan_of(self, state: HybridState) -> tuple[list[Operator], list[HybridState]]:
        path = []
        node: HybridState | None = state
        while node is not None:
            path.append(node)
            node = node.parent
        path.reverse()
        return [n.operator for n in path[1:]], path

    # --- attachments ----------------------------------------------------------------------
    def attempt(self, operator: Operator, geometry: Any, index: int, step: int, backtracking: bool) -> Any:
        """The witness of ``operator``'s checkers at cursor ``index``, or FAILED."""
        spec = self.geometry_of[operator.index]
        if not spec.checkers:
            return None
        witnesses = []
        for attachment, args, resolution in spec.checkers:
            cursor = Cursor(resolution, attachment.dimensions, min(index, resolution - 1))
            witness = self._call_checker(attachment, geometry, args, cursor, operator.name)
            if witness is None:
                self._count(False, backtracking, step, operator, index)
                return FAILED
            witnesses.append(witness)
        self._count(True, backtracking, step, operator, index)
        return witnesses[0] if len(witnesses) == 1 else tuple(witnesses)

    def apply(self, operator: Operator, geometry: Any, witness: Any) -> Any:
        for attachment, args in self.geometry_of[operator.index].effects:
            start = time.perf_counter()
            try:
                geometry = attachment.function(geometry, args, witness)
            except Exception as error:
                raise AttachmentFailure(f"effect applier {attachment.name}{_call_text(args)} raised "
                                        f"{type(error).__name__}: {error} (in action {operator.name})") from error
            finally:
                self.statistics.attachment_time += time.perf_counter() - start
        return geometry

    def _call_checker(self, attachment: Attachment, geometry: Any, args: tuple[str, ...], cursor: Cursor,
                      context: str) -> Any:
        start = time.perf_counter()
        try:
            return attachment.function(geometry, args, cursor)
        except Exception as error:
            raise AttachmentFailure(f"condition checker {attachment.name}{_call_text(args)} raised "
                                    f"{type(error).__name__}: {error} (checking {context}, cursor index "
                                    f"{cursor.index})") from error
        finally:
            self.statistics.attachment_time += time.perf_counter() - start

    def _count(self, success: bool, backtracking: bool, step: int, operator: Operator, index: int) -> None:
        stats = self.statistics
        if success:
            stats.configurations += 1
            stats.backtrack_configurations += backtracking
        else:
            stats.failed_configurations += 1
            stats.backtrack_failures += backtracking
        if self.trace is not None:
            self.trace.append(TraceEvent(step, operator.name, index, success, backtracking))


def _depth(state: HybridState) -> int:
    depth = 0
    while state.parent is not None:
        depth += 1
        state = state.parent
    return depth


def _call_text(args: tuple[str, ...]) -> str:
    return "(" + ", ".join(args) + ")"
