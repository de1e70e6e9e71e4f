"""Running the attachments of one action step: checkers at a cursor index, then effects.

Both the hybrid space (``tamp.hybrid``) and the geometric backtrackers
(``tamp.backtracking``) go through ``GeometricCalls``, so that counting (the seed paper's
Table 1 columns), tracing, memoisation, time limits and error reporting happen in one
place.  An action with several checkers has one *joint* cursor: index ``i`` stands for the
combination of per-checker indices in mixed radix, the first checker's index running
fastest, so that indices ``0 .. product of resolutions - 1`` cover every combination once.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any

from tamp.attachment import UNKNOWN_FAILURE, Attachment, Deferred, Failure
from tamp.sampling import Cursor
from tamp.sexpr import InputError
from tamp.task import Operator

CACHE_ENTRIES = 200_000  # memoised checker results kept (least recently used go first)
RATING_ENTRIES = 4096  # states whose preference ratings are kept, per checker call


class AttachmentFailure(InputError):
    """An attachment raised or broke the API: the run stops and says which call it was."""


# Not an attachment's failure: Ctrl-C, and running out of memory (the command line reports
# that with its own exit code).  Everything else an attachment raises -- SystemExit from
# sys.exit() included -- becomes an AttachmentFailure.
PASSED_THROUGH = (KeyboardInterrupt, MemoryError)


def raised_text(error: BaseException) -> str:
    """``raised ZeroDivisionError: ...``; for sys.exit(), says that an attachment may not end the run."""
    if isinstance(error, SystemExit):
        return (f"called sys.exit({error.code!r}) (raised SystemExit); an attachment must return an answer or "
                f"raise an exception, not end the run")
    return f"raised {type(error).__name__}: {error}"


@dataclass(frozen=True, eq=False)
class HybridState:
    symbolic: int
    geometry: Any
    parent: "HybridState | None" = None
    operator: Operator | None = None
    index: int = -1  # the (joint) cursor index whose sample realised ``operator``; -1 without checkers
    witness: Any = None


@dataclass
class GeometricStatistics:
    """The geometric columns of the seed paper's Table 1 (same meanings as its caption), and more."""

    partial_plans: int = 0  # '#plans': partial plans (hybrid states) made
    configurations: int = 0  # '#conf': checker calls that found a configuration
    failed_configurations: int = 0  # '#fail conf': checker calls that failed
    backtrack_configurations: int = 0  # '#conf bt': of '#conf', made during geometric backtracking
    backtrack_failures: int = 0  # '#fail c bt': of '#fail conf', made during geometric backtracking
    geometric_backtracks: int = 0  # backtracking episodes started
    attachment_time: float = 0.0  # seconds spent inside attachments
    cache_hits: int = 0  # attempts answered from memoised checker results (no call)
    nogood_hits: int = 0  # attempts answered by a stored failure explanation (no call)
    deferred_completed: int = 0  # deferred witness parts (IK, motion plans) computed
    deferred_failed: int = 0  # ... of which failed (each also counted in '#fail conf')
    backjumps: int = 0  # informed backtracking: jumps over actions that cannot help
    costly_failures: int = 0  # failed calls of checkers that do not defer, and failed deferred parts
    episodes_cut: int = 0  # informed backtracking: episodes stopped at their budget (then deepened)
    passes: int = 1  # searches run (iterative deepening of the budget or the resolution)


@dataclass(frozen=True)
class TraceEvent:
    """One checker attempt: plan position (1 = first action), action, cursor index, outcome."""

    step: int
    action: str
    index: int
    success: bool
    backtracking: bool
    source: str = "call"  # "call", "cache" (memoised), "nogood" (stored explanation), "deferred"
    reason: str = ""  # why it failed, when the checker said
    culprits: tuple[str, ...] | None = ()  # the entities it blamed (None: unknown)


@dataclass(frozen=True)
class CheckerCall:
    attachment: Attachment
    arguments: tuple[str, ...]
    resolution: int

    @property
    def key(self) -> tuple[str, tuple[str, ...]]:
        """What the memo files this call's answers under (with the index and the state)."""
        return self.attachment.name, self.arguments


@dataclass(frozen=True)
class EffectCall:
    attachment: Attachment
    arguments: tuple[str, ...]


@dataclass(frozen=True)
class StepGeometry:
    """The attachments of one ground action (or of the goal): what a geometric step runs."""

    label: str  # the action's name, or "the goal"
    checkers: tuple[CheckerCall, ...]
    effects: tuple[EffectCall, ...]

    @property
    def resolution(self) -> int:
        """Joint cursor size: every combination of the checkers' indices (1 without checkers)."""
        return math.prod(call.resolution for call in self.checkers)

    def split(self, index: int) -> tuple[int, ...]:
        """The per-checker indices of joint index ``index`` (the first checker's runs fastest)."""
        if len(self.checkers) == 1:
            return (index,)
        parts = []
        for call in self.checkers:
            index, part = divmod(index, call.resolution)
            parts.append(part)
        return tuple(parts)

    def changes(self) -> "dict[str, frozenset[str] | None] | None":
        """Entities this step's effects set, each with the entities its new value reads.

        None when some effect does not declare what it changes.
        """
        changed: dict[str, frozenset[str] | None] = {}
        for call in self.effects:
            declared = call.attachment.changes
            if declared is None:
                return None
            for position, reads in declared:
                name = call.arguments[position]
                new = None if reads is None else frozenset(call.arguments[r] for r in reads)
                old = changed.get(name, frozenset())
                changed[name] = None if new is None or old is None else old | new
        return changed


@dataclass(frozen=True)
class PendingPart:
    """A deferred part of one checker's witness: ``stage`` 1 came from the checker itself, stage
    s + 1 from the finish of stage s (a costlier part still, such as paths after IK)."""

    position: int  # of the checker in its step
    deferred: Deferred
    stage: int = 1


@dataclass(frozen=True)
class Success:
    """Checkers passed: ``witness`` is what the effects get; ``pending`` parts are not computed yet."""

    witness: Any
    pending: tuple[PendingPart, ...] = ()


Outcome = Success | Failure


def _state_code(geometry: Any, shown: str, call: Callable[[], Any]) -> Any:
    """``call()``, a method of the package's geometric state: like a checker, it may not end
    the run with its own error, which becomes an attachment failure naming ``shown``."""
    try:
        return call()
    except PASSED_THROUGH:
        raise
    except BaseException as error:
        raise AttachmentFailure(f"the geometric state's {shown} ({type(geometry).__name__}) "
                                f"{raised_text(error)}") from error


def entity_values(geometry: Any) -> Mapping[str, Hashable] | None:
    """The state's named entities, if it exposes them."""
    entities = getattr(geometry, "entities", None)
    return _state_code(geometry, "entities()", entities) if callable(entities) else None


def search_key(geometry: Any) -> Hashable:
    """What of the state tells it apart from others for duplicate detection: its
    ``search_key()`` if it has one, else the state itself."""
    key_of = getattr(geometry, "search_key", None)
    return _state_code(geometry, "search_key()", key_of) if callable(key_of) else geometry


def entity_mapper(geometry: Any) -> Callable[[str], str | None] | None:
    """The state's map from problem objects to its entity names (``entity_of``), if it has one."""
    entity_of = getattr(geometry, "entity_of", None)
    if not callable(entity_of):
        return None
    return lambda name: _state_code(geometry, f"entity_of({name!r})", lambda: entity_of(name))


@dataclass
class Memo:
    """Memoised checker answers: exact ones, and failures by their explanations.

    A check is a pure function of (checker, arguments, cursor index, geometric state), so
    its answer is kept under that key.  A failure that names its culprits holds in every
    state where the culprits have the same values; those are kept as *nogoods* under
    (checker, arguments), grouped by culprit names, then by the culprits' values, then by
    index, and asked before calling.  A position tries its indices one after the other in
    the same state, so the indices its nogoods rule out in a state are gathered once per
    state (``_blocked``) and kept up to date as failures are learnt.
    """

    capacity: int = CACHE_ENTRIES
    answers: "OrderedDict[tuple, Any]" = field(default_factory=OrderedDict)
    nogoods: dict[tuple, dict[tuple[str, ...], dict[tuple, dict[int, Failure]]]] = field(default_factory=dict)
    _entities: "OrderedDict[int, tuple[Any, Mapping[str, Hashable] | None]]" = field(default_factory=OrderedDict)
    _blocked: dict[tuple, tuple[Any, dict[int, Failure]]] = field(default_factory=dict)

    def entities(self, geometry: Any) -> Mapping[str, Hashable] | None:
        key = id(geometry)
        known = self._entities.get(key)
        if known is not None and known[0] is geometry:
            return known[1]
        values = entity_values(geometry)
        self._entities[key] = (geometry, values)
        if len(self._entities) > 4096:
            self._entities.popitem(last=False)
        return values

    def answer(self, key: tuple) -> Any:
        found = self.answers.get(key, _MISSING)
        if found is not _MISSING:
            self.answers.move_to_end(key)
        return found

    def remember(self, key: tuple, answer: Any) -> None:
        self.answers[key] = answer
        if len(self.answers) > self.capacity:
            self.answers.popitem(last=False)

    def nogood(self, check: tuple, index: int, geometry: Any) -> Failure | None:
        """A stored failure of this check at ``index`` whose culprits have the same values in ``geometry``.

        Of several, the one of the culprit names stored first.
        """
        if check not in self.nogoods:
            return None
        cached = self._blocked.get(check)
        if cached is None or cached[0] is not geometry:
            cached = self._blocked[check] = (geometry, self._gather(check, geometry))
        return cached[1].get(index)

    def _gather(self, check: tuple, geometry: Any) -> dict[int, Failure]:
        """Every index that a stored failure of ``check`` rules out in ``geometry``."""
        values = self.entities(geometry)
        blocked: dict[int, Failure] = {}
        if values is None:
            return blocked
        for names, by_values in self.nogoods[check].items():
            found = by_values.get(tuple(values.get(name) for name in names))
            if found:
                for index, failure in found.items():
                    blocked.setdefault(index, failure)
        return blocked

    def learn(self, check: tuple, index: int, geometry: Any, failure: Failure) -> None:
        if failure.culprits is None:
            return
        values = self.entities(geometry)
        if values is None:
            return
        names = tuple(sorted(failure.culprits))
        culprit_values = tuple(values.get(n) for n in names)
        groups = self.nogoods.setdefault(check, {})
        new_group = names not in groups
        groups.setdefault(names, {}).setdefault(culprit_values, {})[index] = failure
        cached = self._blocked.get(check)
        if cached is None:
            return
        if new_group or index in cached[1]:  # which stored failure comes first may change: gather again
            del self._blocked[check]
            return
        seen = self.entities(cached[0])
        if seen is not None and tuple(seen.get(n) for n in names) == culprit_values:
            cached[1][index] = failure


_MISSING = object()


class GeometricCalls:
    """Calls a step's checkers and effects, counting, tracing and (optionally) memoising."""

    def __init__(self, memoise: bool, trace: bool) -> None:
        self.statistics = GeometricStatistics()
        self.deferring: set[str] = set()  # checkers seen returning Deferred: their first part is cheap
        self.trace: list[TraceEvent] | None = [] if trace else None
        self.memo = Memo() if memoise else None
        self._ratings: "OrderedDict[tuple, tuple[float, ...]]" = OrderedDict()  # (check, state) -> preference
        self.deadline: Any = None  # a tamp.search.base.Deadline, set by whoever runs the search

    # --- checkers -----------------------------------------------------------------------------
    def attempt(self, spec: StepGeometry, geometry: Any, index: int, step: int, backtracking: bool,
                complete: bool = True) -> Outcome:
        """Run ``spec``'s checkers at joint index ``index`` in ``geometry``.

        With ``complete`` False, deferred witness parts stay pending in the ``Success``.
        """
        if not spec.checkers:
            return Success(None)
        witnesses: list[Any] = []
        pending: list[PendingPart] = []
        called = False
        source = "call"
        for position, (call, part) in enumerate(zip(spec.checkers, spec.split(index))):
            answer, how = self._check(call, geometry, part, spec.label)
            stage = 1
            while True:
                called = called or how == "call"
                if how != "call":
                    source = how
                if not isinstance(answer, Deferred) or not complete:
                    break
                answer, how = self._finish(call, answer, geometry, part, spec.label, stage)
                stage += 1
            if isinstance(answer, Deferred):
                pending.append(PendingPart(position, answer))
                answer = answer.witness
            if isinstance(answer, Failure):
                self._count(False, backtracking, step, spec.label, index, "call" if called else source, real=called,
                            failure=answer)
                return answer
            witnesses.append(answer)
        self._count(True, backtracking, step, spec.label, index, "call" if called else source, real=called)
        witness = witnesses[0] if len(witnesses) == 1 else tuple(witnesses)
        return Success(witness, tuple(pending))

    def goal_outcome(self, spec: StepGeometry, geometry: Any) -> Outcome:
        """Whether each goal checker succeeds at some index of its own (not counted, as before).

        Goal checkers have no effects, so they hold together as soon as each holds alone.  A
        failure blames the culprits of every sample of the first checker that fails.
        """
        for call in spec.checkers:
            culprits: frozenset[str] | None = frozenset()
            for index in range(call.resolution):
                answer, _ = self._check(call, geometry, index, spec.label)
                stage = 1
                while isinstance(answer, Deferred):
                    answer, _ = self._finish(call, answer, geometry, index, spec.label, stage)
                    stage += 1
                if not isinstance(answer, Failure):
                    break
                culprits = None if culprits is None or answer.culprits is None else culprits | answer.culprits
            else:
                return Failure("goal", culprits)
        return Success(None)

    def complete(self, spec: StepGeometry, success: Success, geometry: Any, step: int, index: int,
                 backtracking: bool) -> Outcome:
        """Run the next stage of a success's pending parts in ``geometry``.

        Returns the first failure, or the success with the witnesses as far as they are now
        computed and, pending, the later stages the finishes returned (none: the full witness).
        """
        if not success.pending:
            return success
        witnesses = list(success.witness) if len(spec.checkers) > 1 else [success.witness]
        parts = spec.split(index)
        later: list[PendingPart] = []
        for part in success.pending:
            answer, how = self._finish(spec.checkers[part.position], part.deferred, geometry, parts[part.position],
                                       spec.label, part.stage)
            if isinstance(answer, Failure):
                self._count(False, backtracking, step, spec.label, index, "deferred" if how == "call" else how,
                            real=how == "call", failure=answer)
                return answer
            if isinstance(answer, Deferred):
                later.append(PendingPart(part.position, answer, part.stage + 1))
                answer = answer.witness
            witnesses[part.position] = answer
        return Success(witnesses[0] if len(witnesses) == 1 else tuple(witnesses), tuple(later))

    def _check(self, call: CheckerCall, geometry: Any, index: int, label: str) -> tuple[Any, str]:
        return self._memoised(call.key, index, call, geometry, lambda: self._call_checker(call, geometry, index, label))

    def _memoised(self, check: tuple, index: int, call: CheckerCall, geometry: Any, compute) -> tuple[Any, str]:
        """``compute()``'s answer for ``check`` at ``index`` in ``geometry``: memoised, or a stored
        nogood, or a call.

        Returns the answer and where it came from ("cache", "nogood", "call").
        """
        memo = self.memo
        if memo is None:
            return compute(), "call"
        key = (check, index, geometry)
        try:
            found = memo.answer(key)
        except TypeError as error:
            raise _unhashable(call.attachment, error) from None
        if found is not _MISSING:
            self.statistics.cache_hits += 1
            return found, "cache"
        explained = memo.nogood(check, index, geometry)
        if explained is not None:
            self.statistics.nogood_hits += 1
            return explained, "nogood"
        answer = compute()
        memo.remember(key, answer)
        if isinstance(answer, Failure):
            memo.learn(check, index, geometry, answer)
        return answer, "call"

    def _note(self, call: CheckerCall, answer: Any) -> None:
        if isinstance(answer, Deferred):
            self.deferring.add(call.attachment.name)
        elif isinstance(answer, Failure) and call.attachment.name not in self.deferring:
            self.statistics.costly_failures += 1

    def _call_checker(self, call: CheckerCall, geometry: Any, index: int, label: str) -> Any:
        if self.deadline is not None:
            self.deadline.check()
        attachment = call.attachment
        cursor = Cursor(call.resolution, attachment.dimensions, index)
        answer = normal_answer(self._package_code(
            lambda: attachment.function(geometry, call.arguments, cursor),
            f"condition checker {attachment.name}{_call_text(call.arguments)}",
            f" (checking {label}, cursor index {index})"))
        self._note(call, answer)
        return answer

    def _finish(self, call: CheckerCall, deferred: Deferred, geometry: Any, index: int, label: str,
                stage: int = 1) -> tuple[Any, str]:
        """A stage of the costly part of a deferred witness, run in ``geometry`` (memoised like a check, apart).

        A later stage is keyed by its number too: it continues from what the earlier stages
        computed in the same state, so (stage, check, state) still decides its answer.
        """
        return self._memoised(("finish", stage, call.key), index, call, geometry,
                              lambda: self._call_finish(call, deferred, geometry, index, label))

    def _call_finish(self, call: CheckerCall, deferred: Deferred, geometry: Any, index: int, label: str) -> Any:
        if self.deadline is not None:
            self.deadline.check()
        answer = normal_answer(self._package_code(
            lambda: deferred.finish(geometry),
            f"finishing the witness of {call.attachment.name}{_call_text(call.arguments)}",
            f" (checking {label}, cursor index {index})"))
        self.statistics.deferred_completed += 1
        if isinstance(answer, Failure):
            self.statistics.deferred_failed += 1
            self.statistics.costly_failures += 1
        return answer

    # --- value ordering -----------------------------------------------------------------------
    def preferred(self, spec: StepGeometry, geometry: Any, indices: list[int]) -> list[int]:
        """``indices`` in the order the step's checker prefers in ``geometry`` (see
        ``AttachmentPackage.preference``); as given for steps with none, or several checkers."""
        if len(spec.checkers) != 1 or spec.checkers[0].attachment.preference is None or len(indices) < 2:
            return indices
        call = spec.checkers[0]
        key = (call.key, call.resolution, geometry)
        ratings = self._ratings.get(key)
        if ratings is None:
            ratings = self._ratings[key] = self._rate(call, geometry)
            if len(self._ratings) > RATING_ENTRIES:
                self._ratings.popitem(last=False)
        return sorted(indices, key=lambda index: (ratings[index], index))

    def _rate(self, call: CheckerCall, geometry: Any) -> tuple[float, ...]:
        attachment = call.attachment
        cursors = [Cursor(call.resolution, attachment.dimensions, index) for index in range(call.resolution)]
        ratings = self._package_code(
            lambda: tuple(float(value) for value in attachment.preference(geometry, call.arguments, cursors)),
            f"the preference of {attachment.name}{_call_text(call.arguments)}")
        if len(ratings) != len(cursors) or any(math.isnan(value) for value in ratings):
            raise AttachmentFailure(f"the preference of {attachment.name}{_call_text(call.arguments)} returned "
                                    f"{len(ratings)} ratings for {len(cursors)} samples (or a NaN): it must rate "
                                    f"every sample with a number")
        return ratings

    # --- effects ------------------------------------------------------------------------------
    def apply(self, spec: StepGeometry, geometry: Any, witness: Any) -> Any:
        for call in spec.effects:
            attachment = call.attachment
            geometry = self._package_code(
                lambda: attachment.function(geometry, call.arguments, witness),
                f"effect applier {attachment.name}{_call_text(call.arguments)}", f" (in action {spec.label})")
            try:
                hash(geometry)
            except TypeError as error:
                raise _unhashable(attachment, error, f"effect applier {attachment.name}") from None
        return geometry

    def seen_reads(self, spec: StepGeometry, before: Any, after: Any,
                   changed: frozenset[str]) -> dict[str, frozenset[str] | None]:
        """What each entity the step was seen to change is computed from: what its effects'
        ``reads`` hooks say (``AttachmentPackage.reads``), None (anything) where an effect
        has none or leaves the entity out.  With several effects each must name it."""
        answers = []
        for call in spec.effects:
            hook = call.attachment.reads
            if hook is None:
                return {name: None for name in changed}
            answers.append(self._package_code(lambda: hook(before, after, call.arguments, changed),
                                              f"effect reads {call.attachment.name}{_call_text(call.arguments)}"))
        found: dict[str, frozenset[str] | None] = {}
        for name in changed:
            named = [answer.get(name) for answer in answers]
            found[name] = None if any(reads is None for reads in named) else frozenset().union(*named)
        return found

    def _package_code(self, run: Callable[[], Any], who: str, where: str = "") -> Any:
        """``run()``, the package's own code, timed as attachment time; anything it raises
        (SystemExit too: an attachment may not end the run) is the package's error, naming ``who``."""
        start = time.perf_counter()
        try:
            return run()
        except PASSED_THROUGH:
            raise
        except BaseException as error:
            raise AttachmentFailure(f"{who} {raised_text(error)}{where}") from error
        finally:
            self.statistics.attachment_time += time.perf_counter() - start

    # --- counting -----------------------------------------------------------------------------
    def _count(self, success: bool, backtracking: bool, step: int, label: str, index: int, source: str,
               real: bool, failure: Failure | None = None) -> None:
        if real:
            stats = self.statistics
            if success:
                stats.configurations += 1
                stats.backtrack_configurations += backtracking
            else:
                stats.failed_configurations += 1
                stats.backtrack_failures += backtracking
        if self.trace is not None:
            reason, culprits = ("", ()) if failure is None else (
                failure.reason, None if failure.culprits is None else tuple(sorted(failure.culprits)))
            self.trace.append(TraceEvent(step, label, index, success, backtracking, source, reason, culprits))


def normal_answer(answer: Any) -> Any:
    """A checker's answer as a witness, a ``Deferred`` or a ``Failure``.

    ``None`` and ``False`` are failures with an unknown cause (anything else is a witness,
    however falsy: 0 or an empty tuple can be a legitimate sample).
    """
    if answer is None or answer is False:
        return UNKNOWN_FAILURE
    return answer


def check_hashable(geometry: Any, who: str) -> None:
    try:
        hash(geometry)
    except TypeError as error:
        raise AttachmentFailure(f"{who} returned a geometric state that is not hashable ({error}); geometric "
                                f"states must be immutable values (a frozen dataclass, a tuple)") from None


def _unhashable(attachment: Attachment, error: TypeError, who: str | None = None) -> AttachmentFailure:
    package = attachment.package.name if attachment.package is not None else attachment.origin or attachment.name
    return AttachmentFailure(f"{who or 'attachment package ' + package}: the geometric state is not hashable "
                             f"({error}); package {package} must use immutable values (a frozen dataclass, "
                             f"a tuple) for its states")


def _call_text(args: tuple[str, ...]) -> str:
    return "(" + ", ".join(args) + ")"
