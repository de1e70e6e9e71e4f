"""Pictures of a solved plan: PNG key frames and an animated GIF.

A person judging a plan wants to see it. The plan's robot program is run
on a simulated robot (`sim_robot.py`, collision checks off: the pictures
show the paths as planned) that records snapshots along every motion, held
objects moving with the hand; a fixed camera in front of and above the
table renders them with PyBullet's TinyRenderer, which needs no screen.
Key frames: the start and the end of every action. The GIF: about
`frames_per_action` frames spread evenly over each action's snapshots,
with the key frames held a little longer.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet

from attachments.robot.program import robot_program, run_program
from attachments.robot.sim_robot import SimRobot, Snapshot
from tamp.attachment import SolvedPlan

WIDTH, HEIGHT = 480, 360
GIF_NAME = "plan.gif"
FRAME_MILLISECONDS = 80
KEY_FRAME_MILLISECONDS = 600

# Colours (RGBA) by a word in a region's name, else from the palette.
_NAMED_COLOURS = {
    "red": (0.85, 0.20, 0.20, 1.0), "green": (0.25, 0.70, 0.30, 1.0), "blue": (0.25, 0.40, 0.85, 1.0),
    "grey": (0.55, 0.55, 0.55, 1.0), "gray": (0.55, 0.55, 0.55, 1.0), "yellow": (0.90, 0.80, 0.20, 1.0),
}
_PALETTE = ((0.95, 0.55, 0.10, 1.0), (0.15, 0.55, 0.85, 1.0), (0.60, 0.30, 0.75, 1.0), (0.90, 0.80, 0.20, 1.0),
            (0.20, 0.70, 0.65, 1.0), (0.85, 0.35, 0.55, 1.0))
_TABLE_COLOUR = (0.72, 0.56, 0.38, 1.0)
_OBSTACLE_COLOUR = (0.40, 0.42, 0.46, 1.0)
_FLOOR_COLOUR = (0.86, 0.87, 0.89, 1.0)
# From the front, a little to the right and low: a ceiling (blocksworld's) is seen edge on.
SIDE_VIEW = (1.55, -0.9, 0.55)
# A robot that drives between stations works all over its scene: seen from high above.
OVERHEAD_VIEW = (0.45, -0.55, 1.0)


@dataclass(frozen=True)
class Camera:
    """A fixed view: from in front of the table (+x), above and a little to
    the robot's right, looking at the middle of the table top."""

    eye: tuple[float, float, float] = (1.80, -0.85, 2.05)
    target: tuple[float, float, float] = (0.30, 0.0, 0.92)
    fov: float = 50.0
    width: int = WIDTH
    height: int = HEIGHT


def render_plan(plan: SolvedPlan, out_dir: str | Path, frames_per_action: int = 12,
                camera: Camera | None = None) -> list[Path]:
    """Write key-frame PNGs and plan.gif into `out_dir`; returns their paths
    (PNGs in plan order, then the GIF)."""
    from PIL import Image  # optional dependency, needed only for pictures

    program = robot_program(plan)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    labels = ["initial state"] + [f"{s.number} {s.action}({', '.join(s.args)})" for s in program.segments]
    with SimRobot(program.scene_path, check_collisions=False, record=True) as robot:
        run_program(program, robot)
        camera = camera or framing_camera(robot)  # before the floor is laid
        painter = _Painter(robot, camera, _decorate(robot))
        by_action = _group(robot.snapshots, len(program.segments))
        written: list[Path] = []
        gif_frames: list[Image.Image] = []
        durations: list[int] = []
        for number, group in enumerate(by_action):
            key = painter.image(group[-1], labels[number])
            name = "initial" if number == 0 else f"{program.segments[number - 1].action}"
            path = out / f"frame_{number:02d}_{name}.png"  # action names are validated plain names
            key.save(path)
            written.append(path)
            for snapshot in _spread(group, 1 if number == 0 else frames_per_action)[:-1]:
                gif_frames.append(painter.image(snapshot, labels[number]))
                durations.append(FRAME_MILLISECONDS)
            gif_frames.append(key)
            durations.append(KEY_FRAME_MILLISECONDS)
        durations[-1] = 2 * KEY_FRAME_MILLISECONDS
        gif = out / GIF_NAME
        # Fast octree quantisation: 10x quicker than the default, no visible loss here.
        palette = [frame.quantize(colors=128, method=Image.Quantize.FASTOCTREE) for frame in gif_frames]
        palette[0].save(gif, save_all=True, append_images=palette[1:], duration=durations, loop=0)
        written.append(gif)
    return written


def _group(snapshots: list[Snapshot], actions: int) -> list[list[Snapshot]]:
    """Snapshots per action; an action without motion repeats the last one."""
    groups: list[list[Snapshot]] = [[] for _ in range(actions + 1)]
    for snapshot in snapshots:
        groups[snapshot.action].append(snapshot)
    for number in range(1, actions + 1):
        if not groups[number]:
            groups[number] = [groups[number - 1][-1]]
    return groups


def _spread(group: list[Snapshot], count: int) -> list[Snapshot]:
    """`count` snapshots evenly spread over the group, its last one last."""
    if len(group) <= count:
        return group
    return [group[round(k * (len(group) - 1) / (count - 1))] for k in range(count)] if count > 1 else [group[-1]]


def _decorate(robot: SimRobot) -> dict[int, int]:
    """Colours, coloured region patches and a floor (visual only: the
    robot's collision checks are FCL's and never see these)."""
    world, c = robot.world, robot.world.client
    tables = {box.name for box in robot.scene.tables}
    meshes = {spec.name for spec in robot.scene.fixed_meshes}
    for name, body in world.box_bodies.items():
        named = next((rgba for word, rgba in _NAMED_COLOURS.items() if word in re.split(r"[-_\d]+", name)), None)
        colour = named or (_TABLE_COLOUR if name in tables or robot.scene.supports_of(name) else _OBSTACLE_COLOUR)
        if name in meshes:  # a collision-only body: drawn by a visual twin of its mesh
            spec = robot.scene.fixed_mesh(name)
            shape = pybullet.createVisualShape(pybullet.GEOM_MESH, fileName=str(spec.mesh_path), rgbaColor=colour,
                                               physicsClientId=c)
            pybullet.createMultiBody(0.0, -1, shape, basePosition=spec.pose.position,
                                     baseOrientation=spec.pose.orientation, physicsClientId=c)
            pybullet.changeVisualShape(body, -1, rgbaColor=(0.0, 0.0, 0.0, 0.0), physicsClientId=c)
        else:
            pybullet.changeVisualShape(body, -1, rgbaColor=colour, physicsClientId=c)
    twins = {}
    for index, (name, body) in enumerate(sorted(world.object_bodies.items())):
        colour = next((rgba for word, rgba in _NAMED_COLOURS.items() if word in re.split(r"[-_\d]+", name)),
                      _PALETTE[index % len(_PALETTE)])  # clutter's stick_blue1 is blue
        spec = robot.scene.object(name)
        if spec.mesh_path is None:
            pybullet.changeVisualShape(body, -1, rgbaColor=colour, physicsClientId=c)
            continue
        # A mesh object's collision shape (a hull, a decomposition) has no file the renderer
        # can draw: a visual twin of its mesh follows it (`_Painter.image`).
        shape = pybullet.createVisualShape(pybullet.GEOM_MESH, fileName=str(spec.mesh_path), rgbaColor=colour,
                                           physicsClientId=c)
        twins[body] = pybullet.createMultiBody(0.0, -1, shape, physicsClientId=c)
        pybullet.changeVisualShape(body, -1, rgbaColor=(0.0, 0.0, 0.0, 0.0), physicsClientId=c)
    for index, region in enumerate(robot.scene.regions):
        colour = next((rgba for word, rgba in _NAMED_COLOURS.items() if word in region.name.split("-")),
                      _PALETTE[(index + 3) % len(_PALETTE)])
        size = (region.x_range[1] - region.x_range[0], region.y_range[1] - region.y_range[0])
        centre = ((region.x_range[0] + region.x_range[1]) / 2, (region.y_range[0] + region.y_range[1]) / 2,
                  region.z + 0.0008)
        _visual_box(c, centre, (size[0] / 2, size[1] / 2, 0.0007), colour)
    floor = min((pybullet.getAABB(body, physicsClientId=c)[0][2] for name, body in world.box_bodies.items()
                 if name in meshes), default=0.0)
    _visual_box(c, (0.4, 0.0, min(floor, 0.0) - 0.005), (3.0, 3.0, 0.005), _FLOOR_COLOUR)
    return twins


def framing_camera(robot: SimRobot) -> Camera:
    """The default view for the shipped scenes; for an imported benchmark scene, a lower
    one (SIDE_VIEW) aimed at the middle of the robot and the objects it moves, as far back
    as their extent needs; for one whose robot drives between stations, one from high
    above (OVERHEAD_VIEW)."""
    if not robot.scene.fixed_meshes:
        return Camera()
    c = robot.world.client
    fixed = set(robot.world.box_bodies.values())
    bodies = [pybullet.getBodyUniqueId(k, physicsClientId=c) for k in range(pybullet.getNumBodies(physicsClientId=c))]
    boxes = np.array([pybullet.getAABB(body, link, physicsClientId=c) for body in bodies if body not in fixed
                      for link in range(-1, pybullet.getNumJoints(body, physicsClientId=c))])
    low, high = boxes[:, 0, :].min(axis=0), boxes[:, 1, :].max(axis=0)
    target = (low + high) / 2.0
    direction = np.array(OVERHEAD_VIEW if robot.scene.stations else SIDE_VIEW)
    scale = max(0.8, float(np.linalg.norm(high - low)) / (1.5 if robot.scene.stations else 1.4))
    return Camera(eye=tuple(float(v) for v in target + direction * scale),
                  target=tuple(float(v) for v in target))


def _visual_box(client: int, centre: tuple[float, float, float], half: tuple[float, float, float],
                rgba: tuple[float, float, float, float]) -> int:
    shape = pybullet.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    return pybullet.createMultiBody(0.0, -1, shape, basePosition=centre, physicsClientId=client)


class _Painter:
    """Renders snapshots with the fixed camera, with a caption."""

    def __init__(self, robot: SimRobot, camera: Camera, twins: dict[int, int]) -> None:
        c = robot.world.client
        self.robot = robot
        self.twins = twins  # body -> the visual-only body that follows it
        self.camera = camera
        self.view = pybullet.computeViewMatrix(camera.eye, camera.target, (0.0, 0.0, 1.0), physicsClientId=c)
        self.projection = pybullet.computeProjectionMatrixFOV(
            camera.fov, camera.width / camera.height, 0.05, 30.0, physicsClientId=c
        )

    def image(self, snapshot: Snapshot, caption: str):  # -> PIL.Image.Image
        from PIL import Image, ImageDraw

        self.robot.show(snapshot)
        c = self.robot.world.client
        for body, twin in self.twins.items():
            position, orientation = pybullet.getBasePositionAndOrientation(body, physicsClientId=c)
            pybullet.resetBasePositionAndOrientation(twin, position, orientation, physicsClientId=c)
        width, height, rgba, _, _ = pybullet.getCameraImage(
            self.camera.width, self.camera.height, self.view, self.projection,
            renderer=pybullet.ER_TINY_RENDERER, physicsClientId=self.robot.world.client,
        )
        pixels = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]
        image = Image.fromarray(np.ascontiguousarray(pixels), "RGB")
        draw = ImageDraw.Draw(image)
        draw.rectangle((0, 0, width, 20), fill=(255, 255, 255))
        draw.text((6, 4), caption, fill=(20, 20, 20))
        return image
