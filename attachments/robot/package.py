"""The attachment package "robot": the seed paper's geometric predicates for two arms.

The symbolic domain (`pddl/robot/domain.pddl`) says *what* is picked and placed; these
attachments decide *whether* it can be done and *how*: a grasp yaw, a pose in a region,
and the collision-free arm paths, by inverse kinematics, straight TCP lines and
RRT-Connect (`attachments.robot.primitives`).  Each action has one checker and one effect:

=====================================  =======================================  ==========
checker (precondition)                 effect                                   samples
=====================================  =======================================  ==========
``can-move-pick(h, g, o)``             ``is-picked(h, g, o)``                   grasp yaw
``can-move-place(h, r, o)``            ``is-placed(h, r, o)``                   x, y in r
``can-move-away(h, o)``                ``is-moved-away(h, o)``                  (none)
=====================================  =======================================  ==========

The default resolutions are the paper's 6 grasps and 60 poses ("6 x 60").  For the RA-L
2018 benchmark domains (``pddl/rss2018/``, scenes read by ``benchmark_import``):
``can-move-disc(o, s)`` / ``is-moved`` (Hanoi's move: arm, grasp angle, placement angle,
spot), ``can-pick-up(o)`` / ``is-picked-up`` (arm, grasp angle) and ``can-put-on(o, s)`` /
``is-put-on`` (angle, spot; the arm then goes home), and the observers ``rests-on(o, s)``
and ``free-on-top(o)`` for the initial ``on``, ``on-surface`` and ``clear`` atoms.

Which scene: ``--scene FILE``; else a line ``; scene: NAME.toml`` in the problem file
(NAME relative to the problem's folder, else one of the shipped scenes); else the shipped
scene named like the problem (``pddl/robot/demo1.pddl`` -> ``tamp_scenes/demo1.toml``).
The problem's hands, movable objects, regions and grasps must be the scene's (a mismatch
is an input error naming the scene file and the entry).

Options (``tamp solve --option NAME=VALUE``): ``seed`` (else the environment variable
``TAMP_ROBOT_SEED``, else 1) seeds IK restarts and OMPL; ``placement=border`` makes a
place try the region's border first.  A run is deterministic for a given seed: the same command gives the same plan and
the same counters.  OMPL is seeded once per process, so one process uses one seed.
The motion planner's limits and resolutions are options too (``MOTION_OPTIONS``:
``rrt-nodes``, ``rrt-extensions``, ``rrt-time``, ``rrt-range``, ``check-resolution``,
``line-step``), so that a benchmark can say which node limit its figures were made with.

Statistics (``@robot.statistics``): what this run's predicates cost -- path queries, how
many the direct segment answered, RRT-Connect's tree sizes and which limit stopped the
trees that found nothing, straight lines, IK -- in the statistics block and ``--json``.
"""

from __future__ import annotations

import math
import os
import re
import statistics as statistics_module
from dataclasses import dataclass, replace
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING

from attachments.robot.robot_state import RobotState
from attachments.robot.witnesses import PrimitiveStats
from tamp.attachment import AttachmentPackage, Deferred, Failure, ProblemContext, SolvedPlan
from tamp.sampling import Cursor
from tamp.sexpr import InputError

if TYPE_CHECKING:  # PyBullet, FCL and OMPL load only when a robot problem is solved
    from attachments.robot.scene import Scene
    from attachments.robot.support_moves import PutWitness
    from attachments.robot.witnesses import MoveAwayWitness, PickWitness, PlaceWitness
    from attachments.robot.workcell import PrimitiveSettings, Workcell

robot = AttachmentPackage("robot", description="two-arm pick, place and hand-over (PyBullet, FCL, OMPL)")
robot.option("placement", "where a place samples first: 'uniform' (default: the Halton points over the region) "
                          "or 'border' (its first 8 samples go round the region's border, then uniform)")
robot.option("seed", "seed of the IK restarts and of OMPL (default: TAMP_ROBOT_SEED, else 1); one seed per process")
PLACEMENTS = ("uniform", "border")


@dataclass(frozen=True)
class MotionOption:
    """An option of the motion planner: which `MotionSettings` or `PrimitiveSettings` field it
    sets, the kind and range of its values, and what it does (for ``tamp attachments``)."""

    field: str
    kind: type  # int or float
    low: float  # smallest allowed value
    high: float  # largest allowed value
    unit: str  # of a float's value, in words
    what: str  # what it limits, in a few words (for error messages)
    description: str


MOTION_OPTIONS: dict[str, MotionOption] = {
    "rrt-nodes": MotionOption("max_nodes", int, 2, 10_000_000, "vertices", "RRT-Connect's node limit per path query",
                              "RRT-Connect's tree size limit per path query, both trees together (default 500, "
                              "as in the paper; at least 2, the start and the goal)"),
    "rrt-extensions": MotionOption("max_extensions", int, 1, 100_000_000, "attempts",
                                   "RRT-Connect's extension limit per path query",
                                   "RRT-Connect's extension attempts per path query, valid or not (default 1500)"),
    "rrt-time": MotionOption("time_limit", float, 0.001, 86_400.0, "seconds", "RRT-Connect's time limit per path query",
                             "seconds per RRT-Connect path query, a safety net behind the limits above (default 10)"),
    "rrt-range": MotionOption("rrt_range", float, 1e-4, 100.0, "radians", "RRT-Connect's longest tree edge",
                              "RRT-Connect's longest tree edge in joint space, radians (default 0.6)"),
    "check-resolution": MotionOption("check_resolution", float, 1e-4, 1.0, "metres",
                                     "the collision-check resolution of motions",
                                     "metres: no point of the arm or held object moves farther between two "
                                     "collision-checked configurations of a motion (default 0.02)"),
    "line-step": MotionOption("cartesian_step", float, 1e-4, 1.0, "metres", "the step of straight TCP lines",
                              "metres of TCP travel per IK step of a straight line (approach, descent, lift; "
                              "default 0.02)"),
}
for _name, _spec in MOTION_OPTIONS.items():
    robot.option(_name, _spec.description)

SEED_VARIABLE = "TAMP_ROBOT_SEED"
DEFAULT_SEED = 1
PICK_RESOLUTION = 6  # the paper's Table 1: "6 x 60"
PLACE_RESOLUTION = 60
MOVE_RESOLUTION = 48  # samples of (arm, grasp angle, placement angle[, x, y]) per move
PICK_UP_RESOLUTION = 24  # samples of (arm, grasp angle) per pick-up: 12 angles per arm
PUT_ON_RESOLUTION = 12  # samples of (placement angle[, x, y]) per put-on
# The put-on's own 3 dimensions, then a handover's 5 (support_moves.PUT_ON_SAMPLE_DIMENSIONS,
# handover.HANDOVER_SAMPLE_DIMENSIONS; the module's import would slow the start).
PUT_ON_DIMENSIONS = 8
SCENE_COMMENT = re.compile(r"^\s*;+\s*scene\s*:\s*(\S+)\s*$", re.IGNORECASE | re.MULTILINE)

# PDDL types of the domain and the scene entries they must name.
HAND, GRASP, REGION, MOVABLE = "hand", "grasp", "region", "movable"

# One workcell per (scene file, seed, settings) and process: loading it costs a fraction of a second,
# and OMPL's generator can be seeded only once per process anyway.  The settings (placement, the motion
# options) are part of the key: a workcell answers with its own settings, and states of two workcells
# never compare equal (`RobotState.cell_id`), so no memoised answer crosses from one setting to another.
# It holds no run's counters (those are in the run's states), only what is fixed for its key.
_workcells: dict[tuple[Path, int, "PrimitiveSettings"], "Workcell"] = {}


# --- the initial state ---------------------------------------------------------------------

@robot.initial_state
def initial_state(context: ProblemContext) -> RobotState:
    """The scene's workcell with the arms at home and the objects where the scene puts them."""
    from attachments.robot.scene import SceneError, load_scene_file

    path = scene_path(context)
    seed = seed_from_option(context.options["seed"]) if "seed" in context.options else seed_from_environment()
    settings = settings_from_options(context.options)
    try:
        scene = load_scene_file(path)
        if scene.supports:  # an imported benchmark scene: its names are matched, not typed
            check_problem_names(context, scene)
        else:
            check_problem_against_scene(context, scene)
    except SceneError as error:
        raise InputError(f"robot: {error}") from None
    return RobotState(workcell(scene, seed, settings), _initial_geometry(scene), PrimitiveStats())


def scene_path(context: ProblemContext) -> Path:
    """``--scene``, else the problem's ``; scene: NAME`` line, else the scene named like the problem."""
    if "scene" in context.options:
        return Path(context.options["scene"])
    shipped = Path(str(files("tamp_scenes")))
    try:
        text = context.problem_path.read_text(encoding="utf-8")
    except OSError:
        text = ""
    comment = SCENE_COMMENT.search(text)
    if comment:
        name = comment.group(1)
        for candidate in (context.problem_path.parent / name, shipped / name):
            if candidate.is_file():
                return candidate
        raise InputError(f"robot: {context.problem_path}: the line '; scene: {name}' names no file (looked in "
                         f"{context.problem_path.parent} and {shipped})")
    candidate = shipped / (context.problem_path.stem + ".toml")
    if candidate.is_file():
        return candidate
    raise InputError(f"robot: no scene for problem {context.problem_path}: give --scene FILE, add a line "
                     f"'; scene: NAME.toml' to the problem, or name the problem like a scene in {shipped}")


def seed_from_option(text: str) -> int:
    if not text.strip().isdigit() or len(text.strip()) > 18:
        raise InputError(f"robot: --option seed={text}: the seed must be a non-negative integer")
    return int(text)


def seed_from_environment() -> int:
    text = os.environ.get(SEED_VARIABLE, str(DEFAULT_SEED)).strip()
    if not text.isdigit():
        raise InputError(f"robot: {SEED_VARIABLE} must be a non-negative integer, not {text!r}")
    return int(text)


def settings_from_options(options: dict[str, str]) -> "PrimitiveSettings":
    """The predicates' settings: the defaults, changed by ``placement`` and the motion options."""
    from attachments.robot.workcell import PrimitiveSettings

    placement = options.get("placement", "uniform")
    if placement not in PLACEMENTS:
        raise InputError(f"robot: --option placement={placement}: choose one of {', '.join(PLACEMENTS)}")
    settings = PrimitiveSettings(placement=placement)
    motion = {}
    for name, spec in MOTION_OPTIONS.items():
        if name in options:
            value = motion_option_value(name, options[name])
            if spec.field == "cartesian_step":
                settings = replace(settings, cartesian_step=value)
            else:
                motion[spec.field] = value
    return replace(settings, motion=replace(settings.motion, **motion)) if motion else settings


def motion_option_value(name: str, text: str) -> int | float:
    """The value of motion option ``name``; an InputError saying what is allowed if ``text`` is not one."""
    spec = MOTION_OPTIONS[name]
    allowed = (f"an integer from {int(spec.low)} to {int(spec.high)}" if spec.kind is int
               else f"a number of {spec.unit} from {spec.low:g} to {spec.high:g}")
    try:
        value = int(text) if spec.kind is int else float(text)
    except ValueError:
        value = None
    if value is None or not math.isfinite(value) or not spec.low <= value <= spec.high:
        raise InputError(f"robot: --option {name}={text}: {spec.what} must be {allowed}")
    return value


def workcell(scene: "Scene", seed: int, settings: "PrimitiveSettings | None" = None) -> "Workcell":
    """The process's workcell for this scene file, seed and settings (built on first use)."""
    from attachments.robot.workcell import PrimitiveSettings, Workcell

    settings = settings if settings is not None else PrimitiveSettings()
    key = (scene.path.resolve(), seed, settings)
    cell = _workcells.get(key)
    if cell is None or cell.scene != scene:  # a scene file edited since: build it again
        try:
            cell = Workcell(scene, seed=seed, settings=settings)
        except RuntimeError as error:  # OMPL already seeded differently in this process
            raise InputError(f"robot: {error}") from None
        _workcells[key] = cell
    return cell


def tally(state: RobotState) -> "PrimitiveStats":
    """What the predicates cost so far in this state's run: calls, failures by reason, IK, paths."""
    return state.tally


def _initial_geometry(scene: "Scene"):
    from attachments.robot.state import initial_state as geometric_initial_state

    return geometric_initial_state(scene)


def check_problem_against_scene(context: ProblemContext, scene: "Scene") -> None:
    """Every hand, grasp, region and movable object of the problem is in the scene, and back.

    Errors name the scene file and the entry that is missing, so that whoever edits one of
    the two files sees at once what the other one expects.
    """
    where = f"robot: scene {scene.path}"
    for name in [obj.name for obj in scene.objects] + [r.name for r in scene.regions] + list(scene.robot.hands) \
            + [g.name for g in scene.grasps]:
        if name != name.lower():
            raise InputError(f"{where}: entry name '{name}' must be lower case (PDDL names are)")
    by_type: dict[str, set[str]] = {}
    for obj, kind in context.objects.items():
        by_type.setdefault(kind, set()).add(obj)
    expected = {
        HAND: ({arm for arm in scene.robot.hands}, "[robot.arms.{}]"),
        REGION: ({r.name for r in scene.regions}, "[regions.{}]"),
        MOVABLE: ({o.name for o in scene.objects}, "[objects.{}]"),
        GRASP: ({g.name for g in scene.grasps}, "[grasps.<kind>.{}]"),
    }
    for kind, (names, entry) in expected.items():
        for obj in sorted(by_type.get(kind, ())):
            if obj not in names:
                raise InputError(f"{where} has no entry {entry.format(obj)} for the {kind} '{obj}' of problem "
                                 f"{context.problem_path} (the scene has: {', '.join(sorted(names)) or 'none'})")
    for obj in scene.objects:
        if obj.name not in by_type.get(MOVABLE, set()):
            raise InputError(f"{where}: entry [objects.{obj.name}] is not an object of type {MOVABLE} in problem "
                             f"{context.problem_path}; declare it there or make it an obstacle in the scene")
    for atom in sorted(context.init):
        if atom[0] == "in" and len(atom) == 3:
            _check_initially_in(where, context, scene, atom[1], atom[2])
        elif atom[0] == "grasped":
            raise InputError(f"{where}: problem {context.problem_path} starts with ({' '.join(atom)}), but scenes "
                             f"start with every object resting and every hand empty")


def check_problem_names(context: ProblemContext, scene: "Scene") -> None:
    """Every object of the problem names one object of a benchmark scene
    (`benchmark_import.match_name`); a SceneError naming the scene and the object if not."""
    from attachments.robot.benchmark_import import match_name
    from attachments.robot.scene import SceneError

    names = _scene_names(scene)
    for obj in sorted(context.objects):
        if match_name(obj, names, f"{scene.path}: ") is None:
            raise SceneError(f"{scene.path}: no object of the scene stands for the object '{obj}' of problem "
                             f"{context.problem_path} (the scene has: {', '.join(names)})")


def _scene_names(scene: "Scene") -> tuple[str, ...]:
    return tuple(obj.name for obj in scene.objects) + tuple(spec.name for spec in scene.fixed_meshes)


def scene_name(scene: "Scene", pddl: str) -> str:
    """The scene's name for a PDDL object (`check_problem_names` made sure there is one)."""
    from attachments.robot.benchmark_import import match_name

    return match_name(pddl, _scene_names(scene)) or pddl


def _check_initially_in(where: str, context: ProblemContext, scene: "Scene", obj: str, region: str) -> None:
    try:
        spec, area = scene.object(obj), scene.region(region)
    except KeyError:
        return  # not a movable object and a region: the type checks above speak for these
    pose = spec.initial_pose
    if not (area.contains_disc(pose.x, pose.y, spec.radius) and abs(pose.z - area.z) < 0.01):
        raise InputError(f"{where}: problem {context.problem_path} starts with (in {obj} {region}), but entry "
                         f"[objects.{obj}] stands at ({pose.x}, {pose.y}), outside [regions.{region}]")


def _in_robot_states(answer):
    """The primitives' deferred parts take a GeometricState; the planner hands a RobotState."""
    if isinstance(answer, Deferred):
        finish = answer.finish
        return Deferred(answer.witness, lambda state: _in_robot_states(finish(state.geometry)))
    return answer


# --- pick -----------------------------------------------------------------------------------

@robot.checker("can-move-pick", arity=3, dimensions=1, resolution=PICK_RESOLUTION)
def can_move_pick(state: RobotState, args: tuple[str, ...], cursor: Cursor) -> "PickWitness | Failure | Deferred":
    """A grasp of o by hand h at the sampled yaw, reachable by a collision-free arm path."""
    from attachments.robot.primitives import check_pick

    hand, grasp, obj = args
    scene = state.cell.scene
    if grasp not in {g.name for g in scene.grasps_for(scene.object(obj).kind)}:
        return Failure("wrong-grasp", frozenset())  # not one of the object's kind: never true
    return _in_robot_states(check_pick(state.cell, state.geometry, hand, grasp, obj, cursor.sample(), tally(state)))


# The hand's configuration after a pick comes from IK seeded where the hand was (it may depend on
# anything); the object's grasp from the sample and where the object rested.
@robot.effect("is-picked", arity=3, changes={0: None, 2: (2,)})
def is_picked(state: RobotState, args: tuple[str, ...], witness: "PickWitness") -> RobotState:
    """The arm is at the grasp configuration and the object follows the hand."""
    from attachments.robot.primitives import apply_pick

    return state.with_geometry(apply_pick(state.geometry, witness))


# --- place ----------------------------------------------------------------------------------

@robot.checker("can-move-place", arity=3, dimensions=2, resolution=PLACE_RESOLUTION)
def can_move_place(state: RobotState, args: tuple[str, ...], cursor: Cursor) -> "PlaceWitness | Failure | Deferred":
    """A free spot for o at the sampled (x, y) of region r that hand h can carry it to.

    The object keeps the heading it was picked at; the grasp yaw of the pick decides how
    the fingers stand around it, so backtracking into the pick matters on a crowded tray.
    """
    from attachments.robot.primitives import check_place

    hand, region, obj = args
    cell = state.cell
    u, border = _place_spot(cell, cursor)  # "border": round the border first, then the uniform samples
    return _in_robot_states(check_place(cell, state.geometry, hand, region, obj, u, tally(state), border=border))


@robot.preference("can-move-place")
def place_preference(state: RobotState, args: tuple[str, ...], cursors: "list[Cursor]") -> list[float]:
    """Spots that leave the most room first: the share of the region's free centres each
    sample's footprint would rule out for another object (a corner or a spot against a
    neighbour takes least), the overlapping ones last.  Packing against the rim and the
    neighbours is what a tray that just fits needs; the samples stay the same, only their
    order changes (informed mode)."""
    from attachments.robot.placement import room_taken

    hand, region, obj = args
    cell = state.cell
    return room_taken(cell.scene, state.geometry, region, obj, [_place_spot(cell, cursor) for cursor in cursors])


def _place_spot(cell: "Workcell", cursor: Cursor) -> "tuple[tuple[float, ...], float | None]":
    """What a place's cursor stands for: (u, None) for a uniform sample of the region, or
    (u, t) for the border sample at fraction t of the way round."""
    from attachments.robot.placement import BORDER_SAMPLES

    if cell.settings.placement == "border":
        if cursor.index < BORDER_SAMPLES:
            return cursor.sample(), cursor.value
        cursor = cursor.at(cursor.index - BORDER_SAMPLES)
    return cursor.sample(), None


# The object's new pose is the sample's spot in the region (its heading is the scene's): it depends on
# the sample alone.  The hand's configuration after the retreat may depend on anything.
@robot.effect("is-placed", arity=3, changes={0: None, 2: ()})
def is_placed(state: RobotState, args: tuple[str, ...], witness: "PlaceWitness") -> RobotState:
    """The object rests at the chosen pose; the empty hand waits just above it."""
    from attachments.robot.primitives import apply_place

    return state.with_geometry(apply_place(state.geometry, witness))


# --- move the hand away ---------------------------------------------------------------------

@robot.checker("can-move-away", arity=2, dimensions=1, resolution=1)
def can_move_away(state: RobotState, args: tuple[str, ...], cursor: Cursor) -> "MoveAwayWitness | Failure | Deferred":
    """A collision-free path of the empty hand h from above o back to its home configuration."""
    from attachments.robot.primitives import check_move_hand_away

    hand, obj = args
    return _in_robot_states(check_move_hand_away(state.cell, state.geometry, hand, obj, tally(state)))


# The hand ends at its home configuration, whatever happened before.
@robot.effect("is-moved-away", arity=2, changes={0: ()})
def is_moved_away(state: RobotState, args: tuple[str, ...], witness: "MoveAwayWitness") -> RobotState:
    """The hand is back at home, clear of o, so that the other hand can take it."""
    from attachments.robot.primitives import apply_move_hand_away

    return state.with_geometry(apply_move_hand_away(state.geometry, witness))


# --- move onto a support (the RA-L 2018 benchmarks) -----------------------------------------

@robot.checker("can-move-disc", arity=2, dimensions=5, resolution=MOVE_RESOLUTION)
def can_move_disc(state: RobotState, args: tuple[str, ...], cursor: Cursor) -> "Failure | Deferred":
    """Some arm (u[0]) can pick the disc (grasp angle u[1]), nothing resting on it, and put
    it on the support point or region of ?to (angle u[2], spot u[3], u[4])."""
    from attachments.robot.support_moves import check_move

    scene = state.cell.scene
    obj, owner = (scene_name(scene, arg) for arg in args)
    return _in_robot_states(check_move(state.cell, state.geometry, obj, owner, cursor.sample(), tally(state)))


# The hand that moved the disc is not an argument: the planner compares entities instead.
@robot.effect("is-moved", arity=2)
def is_moved(state: RobotState, args: tuple[str, ...], witness: object) -> RobotState:
    """The disc rests on ?to; the arm that moved it waits above it."""
    from attachments.robot.support_moves import apply_move

    return state.with_geometry(apply_move(state.geometry, witness))


@robot.reads("is-moved")
def support_reads(before: RobotState, after: RobotState, args: tuple[str, ...], changed: frozenset[str]):
    """The object moved or put (?ob, ?support) reads the support it now stands on (`effect_reads`)."""
    from attachments.robot.effect_reads import put_on_reads as reads

    scene = before.cell.scene
    obj, owner = (scene_name(scene, arg) for arg in args)
    return reads(before, after, obj, owner, changed)


# --- pick up and put on, apart (the RA-L 2018 blocksworld) ---------------------------------

@robot.checker("can-pick-up", arity=1, dimensions=2, resolution=PICK_UP_RESOLUTION)
def can_pick_up(state: RobotState, args: tuple[str, ...], cursor: Cursor) -> "Failure | Deferred":
    """Some empty arm (u[0]) can pick ?ob (grasp angle u[1]) from wherever it rests,
    nothing resting on it."""
    from attachments.robot.support_moves import check_pick_up

    (obj,) = (scene_name(state.cell.scene, arg) for arg in args)
    return _in_robot_states(check_pick_up(state.here, state.geometry, obj, cursor.sample(), tally(state),
                                          as_set_down=cursor.index == 0))


@robot.preference("can-pick-up")
def pick_up_preference(state: RobotState, args: tuple[str, ...], cursors: "list[Cursor]") -> list[float]:
    """Grasp angles with the object narrowest between the fingers first (a cube across its
    faces, not its diagonal); the samples stay the same, only their order changes."""
    from attachments.robot.pose import UprightPose
    from attachments.robot.support_moves import pick_up_ratings

    (obj,) = (scene_name(state.cell.scene, arg) for arg in args)
    ratings = pick_up_ratings(state.cell, state.geometry, obj, [cursor.sample() for cursor in cursors])
    resting = state.geometry.placement(obj)
    if isinstance(resting, UprightPose) and resting.set_down_by is not None:
        # sample 0 takes it as the arm that set it down did (`check_pick_up`): first
        ratings = [-1.0 if cursor.index == 0 else rating for cursor, rating in zip(cursors, ratings)]
    return ratings


# The hand is not an argument: the planner compares entities instead.
@robot.effect("is-picked-up", arity=1)
def is_picked_up(state: RobotState, args: tuple[str, ...], witness: "PickWitness") -> RobotState:
    """The arm that picked ?ob holds it above where it rested (the base at the station
    it drove to first, if it drove)."""
    from attachments.robot.support_moves import apply_pick_up

    return state.with_geometry(apply_pick_up(state.cell, state.geometry, witness))


@robot.reads("is-picked-up")
def picked_up_reads(before: RobotState, after: RobotState, args: tuple[str, ...], changed: frozenset[str]):
    """The object held reads where it rested and which hands were empty (`effect_reads`)."""
    from attachments.robot.effect_reads import picked_up_reads as reads

    return reads(before, after, scene_name(before.cell.scene, args[0]), changed)


@robot.checker("can-put-on", arity=2, dimensions=PUT_ON_DIMENSIONS, resolution=PUT_ON_RESOLUTION)
def can_put_on(state: RobotState, args: tuple[str, ...], cursor: Cursor) -> "Failure | Deferred":
    """The arm holding ?ob can put it on the support point or region of ?support (angle
    u[0], spot u[1], u[2]) and go back home; or, where it cannot reach, hand it to the
    other arm, which does (u[3:])."""
    from attachments.robot.support_moves import check_put_on

    scene = state.cell.scene
    obj, owner = (scene_name(scene, arg) for arg in args)
    return _in_robot_states(check_put_on(state.here, state.geometry, obj, owner, cursor.sample(), tally(state)))


@robot.preference("can-put-on")
def put_on_preference(state: RobotState, args: tuple[str, ...], cursors: "list[Cursor]") -> list[float]:
    """Spots with the most room round them first (`support_moves.put_on_ratings`)."""
    from attachments.robot.support_moves import put_on_ratings

    scene = state.cell.scene
    obj, owner = (scene_name(scene, arg) for arg in args)
    return put_on_ratings(state.here, state.geometry, obj, owner, [cursor.sample() for cursor in cursors])


@robot.effect("is-put-on", arity=2)
def is_put_on(state: RobotState, args: tuple[str, ...], witness: "PutWitness") -> RobotState:
    """?ob rests on ?support; the empty arm is back home (the base at the station it drove
    to first, if it drove)."""
    from attachments.robot.support_moves import apply_put_on

    return state.with_geometry(apply_put_on(state.cell, state.geometry, witness))


robot.reads("is-put-on")(support_reads)


# --- what the scene shows at the start (observed fluents) -----------------------------------

@robot.observer("rests-on", arity=2)
def rests_on(state: RobotState, args: tuple[str, ...]) -> bool:
    """?x rests on a support region of ?y in the scene (a surface, a block's top): the
    initial (on-surface ?x ?y) and (on ?x ?y) of the RA-L blocksworld.  Of two fixed
    supports that both hold ?x, one lying on the other (a target pad on its table), only
    the upper one counts: ?x has one support, which a pick-up then takes it off."""
    from attachments.robot.support_moves import resting_on

    scene = state.cell.scene
    obj, owner = (scene_name(scene, arg) for arg in args)
    if obj not in resting_on(scene, state.geometry, owner):
        return False
    return not any(scene.lies_on(upper, owner) and obj in resting_on(scene, state.geometry, upper)
                   for upper, _ in scene.fixed_stacking)


@robot.observer("free-on-top", arity=1)
def free_on_top(state: RobotState, args: tuple[str, ...]) -> bool:
    """Nothing rests on ?x in the scene: the initial (clear ?x)."""
    from attachments.robot.support_moves import resting_on

    scene = state.cell.scene
    (obj,) = (scene_name(scene, arg) for arg in args)
    return not resting_on(scene, state.geometry, obj)


# --- after a plan is found ------------------------------------------------------------------

@robot.plan_output
def write_plan_outputs(plan: SolvedPlan) -> list[str]:
    """The robot program and pictures (``--program``, ``--render``) of attachments.robot.outputs.

    Imported on call: the program writer and the renderer are not needed to plan.
    """
    from attachments.robot.outputs import plan_outputs

    return plan_outputs(plan)


# --- statistics ------------------------------------------------------------------------------

@robot.statistics
def run_statistics(state: RobotState | None) -> dict[str, int | float | str]:
    """This run's motion figures, read from the tally its initial state carries.

    The RA-L 2018 scenes are where RRT-Connect's node limit matters, so beside what the
    predicates cost (calls, IK, collision checks) the figures say how the path queries were
    answered -- by the direct segment or by trees, how large the trees grew, and which limit
    stopped those that found nothing -- and the limits they were made with.
    """
    if not isinstance(state, RobotState):
        return {}
    stats, settings = state.tally, state.cell.settings
    motion, limits = stats.motion, settings.motion
    sizes = motion.tree_sizes
    return {
        "calls": stats.calls,
        "failed_calls": stats.failed,
        "path_queries": motion.path_queries,
        "direct_paths": motion.direct_paths,
        "rrt_queries": motion.rrt_queries,
        "rrt_solved": motion.rrt_solved,
        "invalid_ends": motion.invalid_ends,
        "tree_nodes_median": statistics_module.median(sizes) if sizes else 0,
        "tree_nodes_max": max(sizes, default=0),
        "tree_nodes_total": sum(sizes),
        "failed_node_limit": motion.failed_node_limit,
        "failed_extension_limit": motion.failed_extension_limit,
        "failed_time_limit": motion.failed_time_limit,
        "failed_other": motion.failed_other,
        "line_queries": motion.line_queries,
        "line_failures": motion.line_failures,
        "ik_queries": stats.ik_queries,
        "collision_checks": stats.collision_checks,
        "rrt_nodes": limits.max_nodes,
        "rrt_extensions": limits.max_extensions,
        "rrt_time": limits.time_limit,
        "rrt_range": limits.rrt_range,
        "check_resolution": limits.check_resolution,
        "line_step": settings.cartesian_step,
    }


@robot.statistics_text
def run_statistics_text(figures: dict[str, int | float | str]) -> list[str]:
    """The figures as a reader wants them: one line for paths, one for lines and IK, one for the limits."""
    if not figures:
        return []
    f = figures
    trees = (f"{f['rrt_queries']} RRT-Connect (tree nodes median {f['tree_nodes_median']:g}, max "
             f"{f['tree_nodes_max']}, total {f['tree_nodes_total']})" if f["rrt_queries"] else "0 RRT-Connect")
    failed = [f"{f['failed_node_limit']} failed at the {f['rrt_nodes']}-node limit"]
    if f["failed_extension_limit"]:
        failed.append(f"{f['failed_extension_limit']} at the {f['rrt_extensions']}-extension limit")
    if f["failed_time_limit"]:
        failed.append(f"{f['failed_time_limit']} at the {f['rrt_time']:g} s limit")
    if f["failed_other"]:
        failed.append(f"{f['failed_other']} stopped otherwise")
    if f["invalid_ends"]:
        failed.append(f"{f['invalid_ends']} with an end in collision or out of the joint limits")
    return [
        f"paths: {f['path_queries']} queries, {f['direct_paths']} direct, {trees}, " + ", ".join(failed),
        f"straight lines: {f['line_queries']} queries, {f['line_failures']} failed; IK: {f['ik_queries']} queries; "
        f"collision checks: {f['collision_checks']}",
        f"limits: rrt-nodes {f['rrt_nodes']}, rrt-extensions {f['rrt_extensions']}, rrt-time {f['rrt_time']:g} s, "
        f"rrt-range {f['rrt_range']:g} rad, check-resolution {f['check_resolution']:g} m, "
        f"line-step {f['line_step']:g} m",
    ]
