"""Everything fixed about one planning problem's geometry, in one value.

A `Workcell` bundles the scene description, the kinematic world (its own
PyBullet client), the FCL collision checker and the motion-planning settings,
so that the geometric predicates take one argument for "the robot and its
surroundings" instead of four. One workcell per scene per process; it holds
no planning state (that is the `GeometricState`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

from attachments.robot.collision import CollisionChecker
from attachments.robot.drive_sweep import DriveSweeps
from attachments.robot.finger_screen import FingerScreen
from attachments.robot.mesh_collision import MeshCollisionChecker
from attachments.robot.meshes import is_solid_of_revolution, scene_mesh
from attachments.robot.motion import MotionSettings, seed_ompl
from attachments.robot.overlap_screen import OverlapScreen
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
    """Scene + RobotWorld + CollisionChecker + settings, and the seed.

    A scene whose robot drives between stations (`Scene.stations`) has one workcell per
    station, each with the arms' bases there; they share one table of each other
    (`at_station`), and closing one closes all."""

    def __init__(self, scene: Scene, seed: int | None = 1, settings: PrimitiveSettings | None = None,
                 contact_shapes: bool = False, station: int = 0,
                 stations: dict[int, Workcell] | None = None) -> None:
        # seed None: a workcell for collision checks only (the benchmark importer's), which
        # leaves OMPL's process-wide generator to the run's seed (`seed_ompl` takes one).
        if seed is not None:
            seed_ompl(seed)
        self.scene = scene.at_station(station)  # the robot's arms where this station puts them
        self.seed = seed
        self.settings = settings or PrimitiveSettings()
        self.contact_shapes = contact_shapes
        self.station = station
        self.world = RobotWorld(self.scene, contact_shapes)
        meshes = scene.fixed_meshes or any(obj.mesh_path is not None for obj in scene.objects)
        self.checker = MeshCollisionChecker(self.world) if meshes else CollisionChecker(self.world)
        self.finger_screen = FingerScreen(self.checker)
        self.overlap_screen = OverlapScreen(self.scene)
        # The workcells of the scene's other stations (`Scene.stations`), shared by all of them.
        self._stations = stations if stations is not None else {}
        self._stations[station] = self
        # Which bodies block the drives between stations (`driving`, `drive_sweep`): asked
        # for every sample of an action that drives, so kept per body, and shared.
        first = self._stations[min(self._stations)]
        self.drive_sweeps: DriveSweeps = first.drive_sweeps if first is not self else DriveSweeps()

    @functools.cached_property
    def turn_free(self) -> frozenset[str]:
        """The movable objects that look the same at every heading: upright cylinders, and
        meshes that are solids of revolution about their axis (`is_solid_of_revolution`)."""
        return frozenset(spec.name for spec in self.scene.objects
                         if spec.mesh_path is None or is_solid_of_revolution(scene_mesh(spec.mesh_path)))

    def at_station(self, index: int) -> Workcell:
        """The workcell with the robot's base at station `index` (built on first use):
        the same scene, the arms where that station puts them."""
        cell = self._stations.get(index)
        if cell is None:
            cell = Workcell(self.scene, self.seed, self.settings, self.contact_shapes, index, self._stations)
        return cell

    @classmethod
    def from_scene_file(cls, path: str | Path, seed: int = 1, settings: PrimitiveSettings | None = None,
                        contact_shapes: bool = False) -> Workcell:
        return cls(load_scene_file(path), seed=seed, settings=settings, contact_shapes=contact_shapes)

    def initial_state(self) -> GeometricState:
        return initial_state(self.scene)

    def close(self) -> None:
        for cell in list(self._stations.values()):
            cell.world.close()
        self._stations.clear()

    def __enter__(self) -> Workcell:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
