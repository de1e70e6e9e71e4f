"""Everything fixed about one planning problem's geometry, in one value.

A `Workcell` bundles the scene description, the kinematic world (its own
PyBullet client), the FCL collision checker and the motion-planning settings,
so that the geometric predicates take one argument for "the robot and its
surroundings" instead of four. One workcell per scene per process; it holds
no planning state (that is the `GeometricState`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from attachments.robot.collision import CollisionChecker
from attachments.robot.finger_screen import FingerScreen
from attachments.robot.mesh_collision import MeshCollisionChecker
from attachments.robot.motion import MotionSettings, seed_ompl
from attachments.robot.scene import Scene, load_scene_file
from attachments.robot.state import GeometricState, initial_state
from attachments.robot.world import RobotWorld


@dataclass(frozen=True)
class PrimitiveSettings:
    """How hard the predicates try before they answer "no"."""

    ik_restarts: int = 6  # random restarts per IK query (the first is seeded)
    placement: str = "uniform"  # "border": a place's first samples go round the region's border
    cartesian_step: float = 0.02  # metres of TCP travel per straight-line (IK) step
    motion: MotionSettings = field(default_factory=MotionSettings)


class Workcell:
    """Scene + RobotWorld + CollisionChecker + settings, and the seed."""

    def __init__(self, scene: Scene, seed: int = 1, settings: PrimitiveSettings | None = None,
                 contact_shapes: bool = False) -> None:
        seed_ompl(seed)
        self.scene = scene
        self.seed = seed
        self.settings = settings or PrimitiveSettings()
        self.world = RobotWorld(scene, contact_shapes)
        meshes = scene.fixed_meshes or any(obj.mesh_path is not None for obj in scene.objects)
        self.checker = MeshCollisionChecker(self.world) if meshes else CollisionChecker(self.world)
        self.finger_screen = FingerScreen(self.checker)

    @classmethod
    def from_scene_file(cls, path: str | Path, seed: int = 1, settings: PrimitiveSettings | None = None,
                        contact_shapes: bool = False) -> Workcell:
        return cls(load_scene_file(path), seed=seed, settings=settings, contact_shapes=contact_shapes)

    def initial_state(self) -> GeometricState:
        return initial_state(self.scene)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> Workcell:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
