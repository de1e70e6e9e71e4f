"""Robot programs: a solved plan as one standalone Python script.

As in the paper (its Fig. 3), each action of the plan becomes one script
segment instantiated with the action's objects, grasp, poses and joint
paths: finger motions, an RRT path the executor may shorten, straight TCP
lines it must not, grasp, bind, release. The script runs against the
simulated robot of `sim_robot.py`, which re-checks everything in a fresh
world with its own contact judge (PyBullet's contact queries, not the
planner's collision model) and ends with the goal check, so running the
script validates the plan's geometry independently of the planner.

The script is code built from planner data, and names (objects, regions,
hands, actions) come from PDDL and scene files a user supplies. So every
name must match ``[a-z0-9_-]+`` exactly before it is written anywhere, code
or comment, and it is written as a ``repr`` literal in code; numbers are
written as ``repr(float(x))`` of finite values; file paths only as ``repr``
literals. Finally the text is parsed and every call in it checked against
the few calls a program makes, so a mistake here cannot turn into code.
"""

from __future__ import annotations

import ast
import math
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Union

from attachments.robot.scene import Scene, load_scene_file
from attachments.robot.witnesses import DriveWitness, MoveAwayWitness, PickWitness, PlaceWitness
from tamp.attachment import SolvedPlan

NAME = re.compile(r"[a-z0-9_-]+")

# What the robot may be told, and the calls a generated script may contain.
ROBOT_COMMANDS = frozenset(
    {"begin_action", "move_hand", "execute_path", "move_cartesian", "grasp", "bind", "release", "expect_resting",
     "drive"}
)
_ALLOWED_CALLS = {("robot", name) for name in ROBOT_COMMANDS | {"finish", "finish_any"}} | {
    ("", "SimRobot"), ("sys", "exit"), ("sys.path", "insert")
}

_ALLOWED_IMPORTS = frozenset({"import sys", "from attachments.robot.sim_robot import SimRobot"})

JointPath = tuple[tuple[float, ...], ...]
Argument = Union[str, float, int, bool, JointPath]


class ProgramError(ValueError):
    """The plan cannot be written as a robot program (the message says why)."""


def check_name(value: object, what: str) -> str:
    """`value` if it is a plain PDDL-style name, else ProgramError.

    `fullmatch`, not `match` with ``$``: ``$`` also matches before a
    trailing newline, which is exactly what must not get through.
    """
    if not isinstance(value, str) or NAME.fullmatch(value) is None:
        raise ProgramError(f"{what} {value!r} is not a plain name (only a-z, 0-9, '-' and '_')")
    return value


@dataclass(frozen=True)
class Command:
    """One call of a SimRobot method. Strings in `args` are names."""

    method: str
    args: tuple[Argument, ...]
    keywords: tuple[tuple[str, bool], ...] = ()
    note: str = ""  # fixed text of this module, never data


@dataclass(frozen=True)
class Segment:
    """The commands of one plan action."""

    number: int
    action: str
    args: tuple[str, ...]
    summary: str  # fixed text: the phases, for the comment line
    commands: tuple[Command, ...]


@dataclass(frozen=True)
class RobotProgram:
    scene_path: Path  # absolute
    problem_path: Path | None
    segments: tuple[Segment, ...]
    goal: tuple[tuple[str, str, str], ...]  # ("in", object, region) and ("on", object, support) atoms
    other_goal_atoms: int  # symbolic goal atoms the robot cannot check
    # A goal "(or (and ...) ...)": the geometric atoms of each alternative (then `goal` is unused).
    goal_alternatives: tuple[tuple[tuple[str, str, str], ...], ...] = ()


# -- from a plan to commands ---------------------------------------------------


def robot_program(plan: SolvedPlan) -> RobotProgram:
    """The commands for every action of the plan, names validated."""
    scene_path = _scene_path(plan)
    try:
        scene = load_scene_file(scene_path)
    except (OSError, ValueError) as error:
        raise ProgramError(f"cannot read the scene {scene_path}: {error}") from error
    segments = []
    for number, step in enumerate(plan.steps, start=1):
        action = check_name(step.action, "action")
        args = tuple(check_name(arg, f"argument of {action}") for arg in step.args)
        summaries: list[str] = []
        commands: list[Command] = []
        for witness in _witnesses(step.witness):
            summary, witness_commands = _commands(scene, witness)
            summaries.append(summary)
            commands.extend(witness_commands)
        segments.append(Segment(number, action, args, "; ".join(summaries) or "no robot motion", tuple(commands)))
    goal, others = _geometric_goal(scene, plan.context.goal)
    alternatives = tuple(_geometric_goal(scene, atoms) for atoms in plan.context.goal_alternatives)
    if alternatives:
        others = max(count for _, count in alternatives)
    problem = plan.context.problem_path
    return RobotProgram(scene_path, Path(problem).resolve() if problem else None, tuple(segments), goal, others,
                        tuple(atoms for atoms, _ in alternatives))


# The benchmark domains' predicates for an object resting on a support.
SUPPORT_PREDICATES = ("on", "on-surface")


def _geometric_goal(scene: Scene, atoms: frozenset[tuple[str, ...]]) -> tuple[tuple[tuple[str, str, str], ...], int]:
    """The goal atoms the replay can check, and how many others there are."""
    goal = []
    others = 0
    for atom in sorted(atoms):
        if len(atom) == 3 and atom[0] == "in":
            _, obj, region = atom
            goal.append(("in", _scene_name(scene, "object", obj), _scene_name(scene, "region", region)))
        elif len(atom) == 3 and atom[0] in SUPPORT_PREDICATES and scene.supports:  # a benchmark scene
            _, obj, support = (check_name(name, "goal name") for name in atom)
            goal.append(("on", _scene_name(scene, "object", _matched(scene, obj)),
                         _scene_name(scene, "region", _matched(scene, support))))
        else:
            others += 1
    return tuple(goal), others


def _scene_path(plan: SolvedPlan) -> Path:
    """The scene the plan was made in: the state's workcell, else --scene."""
    cell = getattr(plan.initial_state, "cell", None)
    if cell is not None:
        return Path(cell.scene.path).resolve()
    scene = plan.context.options.get("scene")
    if not scene:
        raise ProgramError("the plan names no scene (no workcell in its state, no 'scene' option)")
    return Path(scene).resolve()


def _witnesses(witness: Any) -> list[Any]:
    """An action's robot witnesses: one, none, or several (a tuple, in the
    order of the action's preconditions)."""
    items = list(witness) if isinstance(witness, tuple) else [witness]
    return [w for w in items if isinstance(w, (PickWitness, PlaceWitness, MoveAwayWitness, DriveWitness))]


def _commands(scene: Scene, witness: PickWitness | PlaceWitness | MoveAwayWitness | DriveWitness
              ) -> tuple[str, list[Command]]:
    if isinstance(witness, DriveWitness):
        station = check_name(scene.stations[witness.end].name, "station")
        homes = [Command("execute_path", (_scene_name(scene, "hand", home.hand), _path(home.path)),
                         (("shorten", True),), "RRT path home before the base drives (may be shortened)")
                 for home in witness.homes]
        return "the arms home, the base drives to the next station", [
            *homes, Command("drive", (station, _path(witness.base_path)), note="back off, across, and in"),
        ]
    hand = _scene_name(scene, "hand", witness.hand)
    obj = _scene_name(scene, "object", witness.obj)
    if isinstance(witness, PickWitness):
        return "open the fingers, RRT path to the approach pose, straight approach, grasp, bind", [
            Command("move_hand", (hand, _number(scene.robot.finger_open)), note="pre-grasp: open the fingers"),
            Command("execute_path", (hand, _path(witness.transit_path)), (("shorten", True),),
                    "RRT path to the approach pose (may be shortened)"),
            Command("move_cartesian", (hand, _path(witness.approach_path)), note="straight down to the grasp"),
            Command("grasp", (hand, obj, _number(witness.finger_opening)), note="close the fingers"),
            Command("bind", (hand, obj), note="the object follows the hand"),
        ]
    if isinstance(witness, PlaceWitness):
        _scene_name(scene, "region", witness.region)
        pose = witness.pose
        return "straight lift, RRT path to above the spot, straight descent, release, straight retreat", [
            Command("move_cartesian", (hand, _path(witness.lift_path)), note="lift straight up"),
            Command("execute_path", (hand, _path(witness.transit_path)), (("shorten", True),),
                    "RRT path to above the spot, carrying (may be shortened)"),
            Command("move_cartesian", (hand, _path(witness.descend_path)), note="straight down to the spot"),
            Command("release", (hand, obj), note="open the fingers, let go"),
            Command("expect_resting", (obj, _number(pose.x), _number(pose.y), _number(pose.z)),
                    note="guard: it stands where the plan put it"),
            Command("move_cartesian", (hand, _path(witness.retreat_path)), note="straight back up"),
        ]
    return "RRT path of the empty hand to its home configuration", [
        Command("execute_path", (hand, _path(witness.path)), (("shorten", True),), "RRT path home (may be shortened)"),
    ]


def _matched(scene: Scene, pddl: str) -> str:
    """The benchmark scene's name for a PDDL object (`benchmark_import.match_name`)."""
    from attachments.robot.benchmark_import import match_name

    names = [spec.name for spec in scene.objects] + [spec.name for spec in scene.fixed_meshes]
    return match_name(pddl, names) or pddl


def _scene_name(scene: Scene, what: str, value: object) -> str:
    name = check_name(value, what)
    known = {
        "hand": scene.robot.hands,
        "object": [spec.name for spec in scene.objects],
        "region": [spec.name for spec in scene.regions] + [spec.owner for spec in scene.supports],
    }[what]
    if name not in known:
        raise ProgramError(f"{what} {name!r} is not in the scene {scene.path}")
    return name


def _number(value: object) -> float:
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        raise ProgramError(f"a robot program cannot hold the number {number!r}")
    return number


def _path(path: Iterable[Sequence[float]]) -> JointPath:
    waypoints = tuple(tuple(_number(v) for v in q) for q in path)
    if not waypoints:
        raise ProgramError("a witness holds an empty path")
    return waypoints


# -- running the commands in-process -------------------------------------------


def run_program(program: RobotProgram, robot: Any) -> None:
    """Drive a SimRobot through the program's commands (what the script does,
    without a subprocess; pictures use it)."""
    for segment in program.segments:
        robot.begin_action(segment.number, segment.action, list(segment.args))
        for command in segment.commands:
            getattr(robot, command.method)(*command.args, **dict(command.keywords))


# -- writing the script --------------------------------------------------------


def program_text(program: RobotProgram) -> str:
    """The script's text; it is parsed and its calls audited before return."""
    project = Path(__file__).resolve().parents[2]
    lines = [
        "#!/usr/bin/env python3",
        "# Robot program written by the tamp planner: one segment per plan action, in the",
        "# style of Karlsson et al. 2012, Fig. 3. Running it replays the plan on a simulated",
        "# robot built fresh from the scene, checks every motion for collisions and the goal",
        "# at the end, and exits with status 0 only if there is no collision and the goal holds.",
        "import sys",
        "",
        f"PROJECT = {_path_literal(project)}",
        f"SCENE = {_path_literal(program.scene_path)}",
        f"PROBLEM = {_path_literal(program.problem_path) if program.problem_path else 'None'}",
        "try:",
        "    from attachments.robot.sim_robot import SimRobot",
        "except ImportError:  # not installed: use the checkout that wrote this program",
        "    sys.path.insert(0, PROJECT)",
        "    from attachments.robot.sim_robot import SimRobot",
        "",
        "robot = SimRobot(SCENE)",
    ]
    for segment in program.segments:
        lines.extend(_segment_lines(segment))
    lines.extend(["", "# Goal check: every (in object region) and (on object support) atom of the goal."])
    if program.other_goal_atoms:
        lines.append(f"# ({int(program.other_goal_atoms)} symbolic goal atoms are not geometric and not checked here.)")
    if program.goal_alternatives:
        lines.append("# The goal is a disjunction: it holds if every atom of one alternative does.")
        lines.append("GOAL_ALTERNATIVES = [")
        for atoms in program.goal_alternatives:
            lines.append("    [")
            lines.extend(f"        ({', '.join(_literal(part) for part in atom)})," for atom in atoms)
            lines.append("    ],")
        lines.extend(["]", "sys.exit(robot.finish_any(GOAL_ALTERNATIVES))", ""])
    else:
        lines.append("GOAL = [")
        lines.extend(f"    ({', '.join(_literal(part) for part in atom)})," for atom in program.goal)
        lines.extend(["]", "sys.exit(robot.finish(GOAL))", ""])
    text = "\n".join(lines)
    _audit(text)
    return text


def write_program(plan: SolvedPlan, path: str | Path) -> str:
    """Write the plan's robot program to `path` (atomically); returns its text."""
    target = Path(path)
    if target.exists() and not target.is_file():  # a device, a folder, a pipe: never replace it
        raise OSError(f"{target} exists and is not a regular file; the robot program is written only to a file")
    text = program_text(robot_program(plan))
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(target.name + ".partial")
    partial.write_text(text, encoding="utf-8")
    partial.chmod(0o755)
    os.replace(partial, target)
    return text


def _segment_lines(segment: Segment) -> list[str]:
    n = int(segment.number)
    call = f"{segment.action}({', '.join(segment.args)})"  # validated names only
    lines = ["", f"# --- step {n}: {call}: {segment.summary}",
             f"robot.begin_action({n}, {_literal(segment.action)}, [{', '.join(_literal(a) for a in segment.args)}])"]
    paths = 0
    for command in segment.commands:
        if command.method not in ROBOT_COMMANDS:
            raise ProgramError(f"unknown robot command {command.method!r}")
        if command.note:
            lines.append(f"# {command.note}")
        args = []
        for arg in command.args:
            if isinstance(arg, tuple):
                paths += 1
                variable = f"path{n}_{paths}"
                lines.append(f"{variable} = [")
                lines.extend(f"    [{', '.join(_literal(v) for v in q)}]," for q in arg)
                lines.append("]")
                args.append(variable)
            else:
                args.append(_literal(arg))
        args.extend(f"{key}={_literal(value)}" for key, value in command.keywords)
        lines.append(f"robot.{command.method}({', '.join(args)})")
    return lines


def _literal(value: Argument) -> str:
    """A Python literal for a name, a bool, an int or a finite float."""
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, str):
        return repr(check_name(value, "name"))
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):
        return repr(_number(value))
    raise ProgramError(f"cannot write {type(value).__name__} into a robot program")


def _path_literal(path: Path) -> str:
    text = repr(str(path))
    if ast.literal_eval(text) != str(path):  # repr of a str always round-trips; be sure
        raise ProgramError(f"cannot write the file name {str(path)!r} into a robot program")
    return text


def _audit(text: str) -> None:
    """Parse the script; every import and call must be one the generator writes."""
    try:
        tree = ast.parse(text)
    except SyntaxError as error:
        raise ProgramError(f"generated program does not parse: {error}") from error
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)) and ast.unparse(node) not in _ALLOWED_IMPORTS:
            raise ProgramError(f"generated program contains an unexpected import: {ast.unparse(node)}")
        if isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Attribute):
                owner = ast.unparse(func.value)
                key = (owner, func.attr)
            else:
                key = ("", ast.unparse(func))
            if key not in _ALLOWED_CALLS:
                raise ProgramError(f"generated program contains an unexpected call {ast.unparse(func)}")
