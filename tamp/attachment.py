"""The semantic-attachment API: how Python code decides external predicates.

An *attachment package* is a module holding an ``AttachmentPackage``.  It declares

* condition checkers, ``checker(state, args, cursor) -> witness | None``: decide an
  external precondition (or goal) atom in a geometric state.  ``args`` are the ground
  arguments of the atom (lower-case object names); ``cursor`` says which sample of the
  predicate's low-discrepancy sequence to use (``cursor.sample()`` in [0, 1)^dimensions).
  Return a witness -- whatever the action's effects need (a pose, a grasp, a path) -- or
  ``None`` when the atom is false for this sample;
* effect appliers, ``effect(state, args, witness) -> new state``: update the geometric
  state for an external effect atom of the same action instance, given the checker's
  witness (``None`` when the action has no checker; a tuple of the witnesses, in the order
  of the precondition, when it has several);
* optionally ``initial_state(context) -> state``: the geometric state at the start,
  ``plan_output(solved_plan) -> [lines]``: write files about a found plan, and
  ``statistics(state) -> {name: number or text}``: the package's own figures for the run
  (``statistics_text(figures) -> [lines]`` says how they read in the statistics block).

Geometric states are immutable, hashable values (a frozen dataclass, a tuple): search
nodes share them freely and use them for duplicate detection, and the planner memoises
checks on them.

Informed geometric backtracking (``--backtracking informed``, the default) works better
the more an attachment says about its geometry; all of it is optional:

* a checker may return a ``Failure(reason, culprits)`` instead of ``None``.  ``culprits``
  names the *entities* of the state that made this sample fail; the promise is that any
  state in which those entities have the same values fails this sample too.  An empty set
  means no earlier choice can help (the sample is out of reach whatever happens before);
  ``None`` (or plain ``None`` as the checker's answer) means "unknown": every earlier
  choice is a suspect;
* a state may expose its entities: a method ``entities() -> Mapping[str, Hashable]`` giving
  the value of each named part (an arm's configuration, an object's pose), and a method
  ``entity_of(name) -> str | None`` giving the entity a problem object stands for (the
  depth-first search then acts first on the objects a failure blamed, `tamp.search.dfs`);
* a state may say which of its differences do not matter to what can follow: a method
  ``search_key() -> Hashable``.  Two states with the same facts and equal search keys are
  one state to the search, which enters only the first it reaches (the robot package leaves
  out the arms' configurations: every action plans its own path from wherever the arms
  are).  Without it the whole state is the key, so a search may enter the same facts and
  placements again and again, once per configuration the arms were left in;
* an effect may declare what it changes: ``changes={position: reads}`` maps the argument
  positions whose entities it sets to the argument positions whose old entities the new value
  is computed from (beside the action's own sample), or to ``None`` when the new value may
  depend on anything in the state.  Without a declaration the planner compares
  ``entities()`` before and after; without either, an effect may change everything.  An
  effect whose changes are seen that way may still say what each new value is computed
  from (``@package.reads(predicate)``); otherwise a seen change may depend on anything;
* a checker may have a *preference* (``@package.preference(predicate)``): the order in which
  informed backtracking tries its samples, e.g. spots that leave the most room first;
* a checker may return ``Deferred(witness, finish)`` after its cheap tests: the costly part
  (IK, motion plans) is run by ``finish(state)`` only once the cheap tests along the whole
  action sequence have passed, and a finish may leave a costlier stage in turn (see
  ``Deferred``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

CHECKER = "checker"
EFFECT = "effect"
OBSERVER = "observer"  # decides a fluent's initial truth from the initial geometric state

Checker = Callable[[Any, tuple[str, ...], Any], Any]
EffectApplier = Callable[[Any, tuple[str, ...], Any], Any]
StatisticValue = int | float | str  # one figure of a package's statistics (``AttachmentPackage.statistics``)


@dataclass(frozen=True)
class Attachment:
    name: str  # "<package>.<predicate>", the name a domain's (:modules ...) uses
    kind: str  # CHECKER or EFFECT
    function: Callable[..., Any]
    arity: int | None = None  # number of ground arguments, None when unknown
    dimensions: int = 1  # of the cursor's samples (checkers)
    resolution: int = 10  # default number of samples per action (checkers)
    origin: str = ""  # where it came from: entry point, file or module
    package: "AttachmentPackage | None" = field(default=None, compare=False, repr=False)
    # Effects: argument position changed -> argument positions read (None: anything); None: undeclared.
    changes: "tuple[tuple[int, tuple[int, ...] | None], ...] | None" = None
    # Checkers: preference(state, args, cursors) -> one rating per cursor, lower tried first (informed).
    preference: "Callable[[Any, tuple[str, ...], Any], Any] | None" = field(default=None, compare=False)
    # Effects: reads(before, after, args, changed) -> {entity: entities read, or None} (``AttachmentPackage.reads``).
    reads: "Callable[[Any, Any, tuple[str, ...], frozenset[str]], Any] | None" = field(default=None, compare=False)

    @property
    def summary(self) -> str:
        doc = (self.function.__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""


@dataclass(frozen=True)
class Failure:
    """Why a checker said no for one sample, and which entities of the state are to blame.

    ``culprits`` None: unknown (anything may be to blame).  An empty set: nothing that an
    earlier action changes can help.  Otherwise the entity names (as in ``entities()``);
    any state where they have the same values fails this sample as well.
    """

    reason: str
    culprits: frozenset[str] | None = None

    def __post_init__(self) -> None:
        if self.culprits is not None and not isinstance(self.culprits, frozenset):
            object.__setattr__(self, "culprits", frozenset(self.culprits))

    def __bool__(self) -> bool:  # a failure is never a witness
        return False


UNKNOWN_FAILURE = Failure("unknown")


class Deferred:
    """A witness whose costly part is computed later by ``finish(state)``.

    A checker returns it after its cheap tests passed (regions, overlaps, reach): ``witness``
    is what the effect applier gets meanwhile, and ``finish(state)`` runs the costly tests (IK,
    motion plans) and returns the full witness, or a ``Failure`` (or None).  ``state`` is the
    state in which the action really happens.  It agrees with the state the checker saw on
    everything the cheap tests read, but entities that earlier deferred actions had not yet
    settled (an arm's configuration, say) may have their real values only now; so the cheap
    tests must not read what a partial witness leaves unsettled, and the effect applier must
    accept both the partial and the full witness.

    ``finish`` may itself return a ``Deferred``: a costlier stage still (the robot's paths,
    after its IK and straight lines), whose ``witness`` the effects get meanwhile.  The
    informed backtracker runs one stage of every action of the sequence, oldest first,
    before any action's next stage, so a sequence whose IK fails somewhere pays for no path.
    A later stage is finished in the same state as the stage before it (or, if an earlier
    action's new stage changed that state, the check starts again).
    """

    __slots__ = ("witness", "finish")

    def __init__(self, witness: Any, finish: Callable[[Any], Any]) -> None:
        self.witness = witness
        self.finish = finish


@dataclass(frozen=True)
class ProblemContext:
    """What a package sees when it builds the initial geometric state."""

    domain_path: Path
    problem_path: Path
    objects: dict[str, str]  # object name -> type name
    init: frozenset[tuple[str, ...]]  # symbolic initial atoms as (predicate, arg, ...)
    goal: frozenset[tuple[str, ...]]  # positive atoms of the goal's top-level conjunction
    options: dict[str, str]  # e.g. {"scene": "scenes/p1.toml"} from the command line
    # A goal that is a disjunction of conjunctions: the positive atoms of each alternative
    # (the RA-L blocksworld's "a on the table, or on either tray"); () for any other goal.
    goal_alternatives: tuple[frozenset[tuple[str, ...]], ...] = ()


@dataclass(frozen=True)
class PlanStep:
    action: str  # schema name
    args: tuple[str, ...]
    cursor_index: int | None  # the cursor index that realised it; None without checkers
    witness: Any
    state_after: Any  # the geometric state after the step


@dataclass(frozen=True)
class SolvedPlan:
    """What a package's plan-output hook receives once a plan is found."""

    context: ProblemContext
    initial_state: Any
    steps: tuple[PlanStep, ...]


class AttachmentPackage:
    """A named group of attachments, with an optional initial-state builder.

    ``attachments = AttachmentPackage("trays")`` then decorate functions with
    ``@attachments.checker("can-place", arity=2)`` and ``@attachments.effect("is-placed", arity=2)``.
    """

    def __init__(self, name: str, initial_state: Callable[[ProblemContext], Any] | None = None,
                 description: str = "") -> None:
        self.name = name
        self.description = description
        self.initial_state_builder = initial_state
        self.plan_output_hook: Callable[[SolvedPlan], list[str]] | None = None
        self.statistics_hook: Callable[[Any], dict[str, StatisticValue]] | None = None
        self.statistics_text_hook: Callable[[dict[str, StatisticValue]], list[str]] | None = None
        self.attachments: dict[str, Attachment] = {}
        self.options: dict[str, str] = {}  # option name -> what it does (``--option NAME=VALUE``)
        self.origin = ""

    def option(self, name: str, description: str) -> None:
        """Declare an option users set with ``--option NAME=VALUE``; the value reaches
        ``initial_state(context)`` as ``context.options[NAME]`` (a string)."""
        self.options[name] = description

    def checker(self, predicate: str, arity: int | None = None, dimensions: int = 1,
                resolution: int = 10) -> Callable[[Checker], Checker]:
        def register(function: Checker) -> Checker:
            self._add(Attachment(f"{self.name}.{predicate}", CHECKER, function, arity, dimensions,
                                 resolution, package=self))
            return function
        return register

    def effect(self, predicate: str, arity: int | None = None,
               changes: "dict[int, tuple[int, ...] | None] | None" = None
               ) -> Callable[[EffectApplier], EffectApplier]:
        """Register an effect applier.

        ``changes`` (optional) declares which argument positions' entities the effect sets and
        what each new value is computed from: ``{0: None, 2: ()}`` says argument 0's entity
        may get a value that depends on the whole state, and argument 2's entity a value that
        depends on the action's sample alone.  Informed backtracking uses it to tell which
        earlier choice can change a culprit.
        """
        declared = None if changes is None else tuple(sorted(
            (int(position), None if reads is None else tuple(int(r) for r in reads))
            for position, reads in changes.items()))
        if declared is not None and arity is not None:
            for position, reads in declared:
                if not 0 <= position < arity or any(not 0 <= r < arity for r in reads or ()):
                    raise ValueError(f"effect {self.name}.{predicate}: 'changes' names an argument position "
                                     f"outside 0..{arity - 1}")

        def register(function: EffectApplier) -> EffectApplier:
            self._add(Attachment(f"{self.name}.{predicate}", EFFECT, function, arity, package=self,
                                 changes=declared))
            return function
        return register

    def observer(self, predicate: str, arity: int | None = None) -> Callable[[Callable[..., bool]], Callable[..., bool]]:
        """Register an observer: ``function(state, args) -> bool`` says whether a fluent holds
        in the initial geometric state (``state`` as the initial-state builder made it).

        A domain declares it ``(on ?x ?y observer pkg.rests-on)``; the predicate stays an
        ordinary fluent that actions add and delete, but its initial atoms are the observer's
        for every tuple of objects of the declared types, not the problem's: where a scene and
        a problem file disagree about where things are (the RA-L blocksworld's files do), the
        scene is what the robot sees.  Each disagreement is reported as a warning.
        """
        def register(function: Callable[..., bool]) -> Callable[..., bool]:
            self._add(Attachment(f"{self.name}.{predicate}", OBSERVER, function, arity, package=self))
            return function
        return register

    def preference(self, predicate: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        """Register the order in which informed backtracking tries a checker's samples.

        ``preference(state, args, cursors) -> [float, ...]`` rates the samples at the given
        cursors (every index of the resolution, in order) in ``state`` without deciding them
        (cheaply: it is not counted as a call, and asked once per state): lower is tried
        first, ties in cursor order.  It is CSP value ordering -- a place might prefer spots
        that leave the most room -- so it changes which witness is found first, never whether
        one is: every sample is still tried.  The chronological and "off" modes keep the
        cursor order (the paper's odometer).  Declare it after its checker.
        """
        def register(function: Callable[..., Any]) -> Callable[..., Any]:
            self._refine(f"{self.name}.{predicate}", CHECKER, "preference", "condition checker", preference=function)
            return function
        return register

    def reads(self, predicate: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        """Register what the new values of an effect's seen changes are computed from.

        An effect without ``changes`` (the set of entities it sets depends on its sample:
        which arm picked) is compared before and after, and each entity it changed may then
        depend on anything, so every earlier choice is a suspect of a failure it is blamed
        for.  ``reads(before, after, args, changed) -> {entity: entities, or None}`` says,
        for the entities in ``changed`` (names as in ``entities()``), which entities of
        ``before`` each new value is computed from, beside the action's own sample: ``()``
        for none (an arm sent home), ``None`` for anything (an arm's configuration from IK
        seeded where it was).  An entity it leaves out may depend on anything.  It must be
        sound: an earlier choice that can change a new value must change one of the
        entities named for it.  Declare it after its effect.
        """
        def register(function: Callable[..., Any]) -> Callable[..., Any]:
            name = f"{self.name}.{predicate}"
            if name in self.attachments and self.attachments[name].changes is not None:
                raise ValueError(f"reads {name}: the effect declares its changes already")
            self._refine(name, EFFECT, "reads", "effect", reads=function)
            return function
        return register

    def initial_state(self, function: Callable[[ProblemContext], Any]) -> Callable[[ProblemContext], Any]:
        self.initial_state_builder = function
        return function

    def plan_output(self, function: Callable[[SolvedPlan], list[str]]) -> Callable[[SolvedPlan], list[str]]:
        """Register a hook that writes files about a found plan (a robot program, pictures).

        It returns one line per thing written, which the command line prints.
        """
        self.plan_output_hook = function
        return function

    def statistics(self, function: Callable[[Any], dict[str, StatisticValue]]
                   ) -> Callable[[Any], dict[str, StatisticValue]]:
        """Register a hook reporting the package's own figures for a run (what its geometry cost).

        ``statistics(state) -> {name: int | float | str}`` gets the run's initial geometric
        state (what ``initial_state`` built; None without one) whenever the planner reports
        its statistics: at the end of the run, solved or not, and at a time limit.  The
        package keeps its counters where that state leads it -- in the state itself, or
        in something the state refers to -- so that two runs in one process never mix.  The
        figures go into ``--json`` under ``statistics.packages.<package name>``; the
        statistics block prints them as ``statistics_text`` says, else one ``name: value``
        line each.  It must be cheap and must not change anything the search reads.
        """
        self.statistics_hook = function
        return function

    def statistics_text(self, function: Callable[[dict[str, StatisticValue]], list[str]]
                        ) -> Callable[[dict[str, StatisticValue]], list[str]]:
        """Register how the package's figures read in the statistics block: ``text(figures) -> [lines]``."""
        self.statistics_text_hook = function
        return function

    def _refine(self, name: str, kind: str, hook: str, shown: str, **fields: Any) -> None:
        """Add a hook (``fields``) to the declared attachment ``name`` of kind ``kind``."""
        attachment = self.attachments.get(name)
        if attachment is None or attachment.kind != kind:
            raise ValueError(f"{hook} {name}: declare the {shown} {name} first")
        self.attachments[name] = updated = replace(attachment, **fields)
        try:
            attachment.function.tamp_attachment = updated  # type: ignore[attr-defined]
        except AttributeError:
            pass

    def _add(self, attachment: Attachment) -> None:
        if attachment.name in self.attachments:
            raise ValueError(f"attachment {attachment.name} is declared twice")
        self.attachments[attachment.name] = attachment
        try:  # lets a domain name the function by its Python path and still find its metadata
            attachment.function.tamp_attachment = attachment  # type: ignore[attr-defined]
        except AttributeError:
            pass
