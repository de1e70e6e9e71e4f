"""Small robot-free attachment packages for tests of the planner's geometric machinery.

* ``dials``: an action with two condition checkers; only one combination of their cursor
  indices works (checker 1 at index 2, checker 2 at index 1), so the planner must try the
  joint cursor's combinations, not only equal indices.
* ``lamps``: a lamp put at a sampled position along [0, 1); the goal's own checker ``lit``
  wants it below 0.3, which its first sample (0.5) is not: geometric backtracking must
  revisit the place action when the goal checker fails.
* ``ranked``: a lamp whose checker takes any sample, with a preference for the last ones
  (and, for the test of a broken preference, one that rates too few samples).
* ``stages``: lamps whose checker defers two stages, a cheap-ish "ik" and a costly "path"
  (like the robot's IK then RRT-Connect), each appending a line to the file of the option
  ``log``; lamp b's "ik" fails unless lamp a stands at 0.25, blaming a.  The log shows in
  which order the planner settles the stages.
* ``gates``: a gate can be passed unless its name is in the option ``shut`` (comma
  separated); a goal of alternatives that need different gates must turn from the one the
  heuristic likes to one the geometry allows (``tamp.search.alternatives``).
* ``crates``: one hand picks crates from spots and drops them on spots; the option
  ``guards`` (``spot>guard,...``) makes every pick from and drop on a spot fail while a
  crate stands on its guard spot, blaming that crate (a stick in front of the one to
  pick, sticks beside the target): the depth-first search must act on the blamed crate
  first (``tamp.search.dfs``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from tamp.attachment import AttachmentPackage, Deferred, Failure, ProblemContext

dials = AttachmentPackage("dials", description="two checkers, one working combination")


@dataclass(frozen=True)
class Dials:
    tuned: tuple[tuple[str, tuple[int, int]], ...] = ()


@dials.initial_state
def no_dials(context: ProblemContext) -> Dials:
    return Dials()


@dials.checker("first-ok", arity=1, resolution=3)
def first_ok(state: Dials, args: tuple[str, ...], cursor) -> int | Failure:
    return cursor.index if cursor.index == 2 else Failure("first-wrong", frozenset())


@dials.checker("second-ok", arity=1, resolution=3)
def second_ok(state: Dials, args: tuple[str, ...], cursor) -> int | Failure:
    return cursor.index if cursor.index == 1 else Failure("second-wrong", frozenset())


@dials.effect("is-tuned", arity=1, changes={0: ()})
def is_tuned(state: Dials, args: tuple[str, ...], witness: tuple[int, int]) -> Dials:
    return replace(state, tuned=tuple(sorted(state.tuned + ((args[0], tuple(witness)),))))


lamps = AttachmentPackage("lamps", description="a lamp whose position the goal checks")


@dataclass(frozen=True)
class Lamps:
    positions: tuple[tuple[str, float], ...] = ()

    def entities(self) -> dict[str, float]:
        return dict(self.positions)


@lamps.initial_state
def no_lamps(context: ProblemContext) -> Lamps:
    return Lamps()


@lamps.checker("can-put", arity=1, resolution=4)
def can_put(state: Lamps, args: tuple[str, ...], cursor) -> float:
    return cursor.value


@lamps.effect("is-put", arity=1, changes={0: ()})
def is_put(state: Lamps, args: tuple[str, ...], witness: float) -> Lamps:
    return replace(state, positions=tuple(sorted(state.positions + ((args[0], witness),))))


@lamps.checker("lit", arity=1, resolution=1)
def lit(state: Lamps, args: tuple[str, ...], cursor) -> bool | Failure:
    position = dict(state.positions).get(args[0])
    if position is not None and position < 0.3:
        return True
    return Failure("too-far", frozenset({args[0]}))


broken = AttachmentPackage("broken", description="effects that break the API")


@dataclass(frozen=True)
class Plain:
    pass


@broken.initial_state
def plain(context: ProblemContext) -> Plain:
    return Plain()


@broken.checker("always", arity=1, resolution=1)
def always(state, args, cursor) -> bool:
    return True


@broken.effect("as-list", arity=1)
def as_list(state, args, witness) -> list:
    return [state]


stages = AttachmentPackage("stages", description="lamps whose witnesses are finished in two stages")
stages.option("log", "file to which every finished stage appends a line")


@dataclass(frozen=True)
class StagedLamps:
    log: str
    positions: tuple[tuple[str, float], ...] = ()

    def entities(self) -> dict[str, float]:
        return dict(self.positions)


@stages.initial_state
def staged_lamps(context: ProblemContext) -> StagedLamps:
    return StagedLamps(context.options["log"])


def _log(state: StagedLamps, line: str) -> None:
    with open(state.log, "a", encoding="utf-8") as log:
        log.write(line + "\n")


@stages.checker("can-stand", arity=1, resolution=2)
def can_stand(state: StagedLamps, args: tuple[str, ...], cursor) -> Deferred:
    lamp, value = args[0], cursor.value

    def path(real: StagedLamps) -> float:
        _log(real, f"path {lamp} {value}")
        return value

    def ik(real: StagedLamps) -> Deferred | Failure:
        _log(real, f"ik {lamp} {value}")
        if lamp == "b" and real.entities().get("a") != 0.25:
            return Failure("ik", frozenset({"a"}))
        return Deferred(value, path)

    return Deferred(value, ik)


@stages.effect("stands", arity=1, changes={0: ()})
def stands(state: StagedLamps, args: tuple[str, ...], witness: float) -> StagedLamps:
    return replace(state, positions=tuple(sorted(state.positions + ((args[0], witness),))))


ranked = AttachmentPackage("ranked", description="a checker whose preference reverses the cursor order")


@ranked.initial_state
def ranked_lamps(context: ProblemContext) -> Lamps:
    return Lamps()


@ranked.checker("can-put", arity=1, resolution=4)
def can_put_anywhere(state: Lamps, args: tuple[str, ...], cursor) -> float:
    return cursor.value


@ranked.preference("can-put")
def last_first(state: Lamps, args: tuple[str, ...], cursors) -> list[float]:
    return [-cursor.index for cursor in cursors]


@ranked.effect("is-put", arity=1, changes={0: ()})
def is_put_ranked(state: Lamps, args: tuple[str, ...], witness: float) -> Lamps:
    return replace(state, positions=tuple(sorted(state.positions + ((args[0], witness),))))


@ranked.checker("can-put-badly", arity=1, resolution=4)
def can_put_badly(state: Lamps, args: tuple[str, ...], cursor) -> float:
    return cursor.value


@ranked.preference("can-put-badly")
def too_few(state: Lamps, args: tuple[str, ...], cursors) -> list[float]:
    return [0.0]


gates = AttachmentPackage("gates", description="gates that can be passed unless shut")
gates.option("shut", "comma-separated gates that cannot be passed")


@dataclass(frozen=True)
class Gates:
    shut: frozenset[str]
    passed: tuple[str, ...] = ()


@gates.initial_state
def open_gates(context: ProblemContext) -> Gates:
    return Gates(frozenset(name for name in context.options.get("shut", "").split(",") if name))


@gates.checker("can-pass", arity=1, resolution=2)
def can_pass(state: Gates, args: tuple[str, ...], cursor) -> bool | Failure:
    return True if args[0] not in state.shut else Failure("shut", frozenset())


@gates.effect("is-passed", arity=1, changes={0: ()})
def is_passed(state: Gates, args: tuple[str, ...], witness: bool) -> Gates:
    return replace(state, passed=tuple(sorted(state.passed + (args[0],))))


crates = AttachmentPackage("crates", description="crates that guard spots")
crates.option("guards", "comma-separated spot>guard pairs: a crate on guard blocks the spot")


@dataclass(frozen=True)
class Crates:
    guards: tuple[tuple[str, str], ...]
    where: tuple[tuple[str, str], ...]  # crate -> spot ("" while held), sorted

    def entities(self) -> dict[str, str]:
        return dict(self.where)

    def entity_of(self, name: str) -> str | None:
        return name if name in dict(self.where) else None

    def blocker(self, spot: str) -> str | None:
        for guarded, guard in self.guards:
            if guarded == spot:
                return next((crate for crate, at in self.where if at == guard), None)
        return None

    def moved(self, crate: str, spot: str) -> "Crates":
        return replace(self, where=tuple(sorted({**dict(self.where), crate: spot}.items())))


@crates.initial_state
def crates_where_the_problem_puts_them(context: ProblemContext) -> Crates:
    guards = tuple(tuple(pair.split(">")) for pair in context.options.get("guards", "").split(",") if pair)
    where = tuple(sorted((atom[1], atom[2]) for atom in context.init if atom[0] == "at"))
    return Crates(guards, where)  # type: ignore[arg-type]


@crates.checker("can-pick", arity=1, resolution=1)
def can_pick(state: Crates, args: tuple[str, ...], cursor) -> bool | Failure:
    blocker = state.blocker(dict(state.where)[args[0]])
    return True if blocker is None else Failure("guarded", frozenset({args[0], blocker}))


@crates.effect("is-picked", arity=1, changes={0: ()})
def is_picked(state: Crates, args: tuple[str, ...], witness: bool) -> Crates:
    return state.moved(args[0], "")


@crates.checker("can-drop", arity=2, resolution=1)
def can_drop(state: Crates, args: tuple[str, ...], cursor) -> bool | Failure:
    occupant = next((crate for crate, at in state.where if at == args[1]), None)
    if occupant is not None:
        return Failure("occupied", frozenset({args[0], occupant}))
    blocker = state.blocker(args[1])
    return True if blocker is None else Failure("guarded", frozenset({args[0], blocker}))


@crates.effect("is-dropped", arity=2, changes={0: ()})
def is_dropped(state: Crates, args: tuple[str, ...], witness: bool) -> Crates:
    return state.moved(args[0], args[1])
