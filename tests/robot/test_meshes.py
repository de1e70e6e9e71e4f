"""OBJ meshes: read exactly, refused with file, line and reason; their FCL and PyBullet shapes.

Hand-written OBJ files first, then the benchmark's meshes (marked ``rss2018``: --rss2018 DIR
or TAMP_RSS2018, else skipped saying so), with real python-fcl and PyBullet.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import fcl
import numpy as np
import pytest

import helpers
from attachments.robot import link_geometry, meshes
from attachments.robot.meshes import (TriangleMesh, convexity, fcl_convex_hull, fcl_mesh, is_nearly_convex,
                                      is_solid_of_revolution, pybullet_movable_shape, pybullet_static_shape, read_obj,
                                      write_obj)
from attachments.robot.pose import Pose
from attachments.robot.quiet import pybullet
from attachments.robot.scene import SceneError
from attachments.robot.scene_xml import load_benchmark_scene

CUBE = """# a unit cube, quads, the way Blender writes them
mtllib cube.mtl
o Cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vn 0 0 -1
usemtl Material
s off
g side
f 1/1/1 4/1/1 3/1/1 2/1/1
f 5//1 6//1 7//1 8//1
f 1/1 2/1 6/1 5/1
f 2 3 7 6
f -5 -1 -2 -6
f 4 1 5 8
"""

# A U: a 3 x 1 x 1 block with the middle third of its top half cut away (x 1..2, z 0.5..1).
U_POINTS = [(0, 0, 0), (3, 0, 0), (3, 0, 1), (2, 0, 1), (2, 0, 0.5), (1, 0, 0.5), (1, 0, 1), (0, 0, 1)]


def u_mesh(depth: float = 1.0) -> TriangleMesh:
    """The U extruded along y: 8 front and 8 back vertices, the outline's faces and two caps."""
    front = [(x, 0.0, z) for x, _, z in U_POINTS]
    back = [(x, depth, z) for x, _, z in U_POINTS]
    vertices = np.array(front + back, dtype=float)
    triangles = [(0, 1, 4), (0, 4, 5), (1, 2, 3), (1, 3, 4), (0, 5, 6), (0, 6, 7)]  # front cap, 3 convex parts
    triangles += [(a + 8, c + 8, b + 8) for a, b, c in triangles]  # back cap, wound the other way
    for k in range(8):  # the sides, outward
        j = (k + 1) % 8
        triangles += [(k, k + 8, j + 8), (k, j + 8, j)]
    return TriangleMesh(vertices=vertices, triangles=np.array(triangles), source="U")


def fcl_object(geometry: fcl.CollisionGeometry, position: tuple[float, float, float] = (0.0, 0.0, 0.0),
               pose: Pose | None = None) -> fcl.CollisionObject:
    pose = pose or Pose(position)
    x, y, z, w = pose.orientation
    return fcl.CollisionObject(geometry, fcl.Transform(np.array([w, x, y, z]), np.array(pose.position)))


def collide(a: fcl.CollisionObject, b: fcl.CollisionObject) -> bool:
    return fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0


@pytest.fixture
def client():
    """A PyBullet DIRECT client of our own."""
    client = pybullet.connect(pybullet.DIRECT)
    yield client
    pybullet.disconnect(physicsClientId=client)


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Hulls and decompositions go to a fresh cache folder."""
    monkeypatch.setenv(link_geometry.CACHE_VARIABLE, str(tmp_path / "cache"))
    return tmp_path / "cache"


def touches(client: int, shape: int, mass: float, probe: tuple[float, float, float], radius: float = 0.05) -> bool:
    """Whether a small sphere at `probe` touches a body made of `shape` at the origin."""
    body = pybullet.createMultiBody(mass, shape, physicsClientId=client)
    ball = pybullet.createMultiBody(0, pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=radius,
                                                                     physicsClientId=client),
                                    basePosition=probe, physicsClientId=client)
    contacts = pybullet.getClosestPoints(body, ball, 0.0, physicsClientId=client)
    pybullet.removeBody(ball, physicsClientId=client)
    pybullet.removeBody(body, physicsClientId=client)
    return bool(contacts)


# --- reading hand-written OBJ files ----------------------------------------------------------------

def test_an_obj_file_reads_with_every_face_form_and_fans(tmp_path: Path) -> None:
    path = tmp_path / "cube.obj"
    path.write_text(CUBE)
    mesh = read_obj(path)
    assert mesh.source == str(path)
    assert mesh.vertices.dtype == np.float64 and mesh.vertices.shape == (8, 3)
    assert mesh.triangles.dtype == np.int64 and mesh.triangles.shape == (12, 3)
    assert mesh.vertices[6].tolist() == [1.0, 1.0, 1.0]
    # 1 4 3 2 -> fan (1 4 3) (1 3 2), 0-based; -5 -1 -2 -6 after 8 vertices is 4 8 7 3.
    assert mesh.triangles[:2].tolist() == [[0, 3, 2], [0, 2, 1]]
    assert mesh.triangles[8:10].tolist() == [[3, 7, 6], [3, 6, 2]]
    assert mesh.bounds == ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    assert mesh.volume == pytest.approx(1.0)
    assert not mesh.vertices.flags.writeable and not mesh.triangles.flags.writeable


def test_a_pentagon_is_cut_into_a_fan_of_three(tmp_path: Path) -> None:
    path = tmp_path / "pentagon.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 2 0\nv 0 1 0 1.0\nf 1 2 3 4 5\n")
    assert read_obj(path).triangles.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]]


BAD_OBJ = {
    "few coordinates": ("v 1 2\n", 1, "a vertex needs x y z (then optionally w, or r g b), got 2 numbers"),
    "word": ("v 0 0 0\nv 1 a 0\n", 2, "a vertex needs numbers, got '1 a 0'"),
    "nan": ("v nan 0 0\n", 1, "vertex coordinates must be finite"),
    "index 0": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4, "face vertex index 0 (OBJ counts from 1)"),
    "before first": ("v 0 0 0\nv 1 0 0\nf -1 -2 -3\n", 3, "face vertex -3 reaches before the first vertex"),
    "bad entry": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x/3\n", 4, "bad face vertex 'x/3'"),
    "two corners": ("v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "a face needs at least 3 vertices, got 2"),
    "curve": ("v 0 0 0\ncurv 0 1 1 2\n", 2, "unsupported OBJ statement 'curv'"),
    "too far": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n", 5, "a face names vertex 9, but the file has 3"),
}


@pytest.mark.parametrize("case", sorted(BAD_OBJ))
def test_a_bad_obj_names_file_line_and_reason(tmp_path: Path, case: str) -> None:
    text, line, reason = BAD_OBJ[case]
    path = tmp_path / "bad.obj"
    path.write_text(text)
    with pytest.raises(SceneError) as raised:
        read_obj(path)
    assert str(raised.value).startswith(f"{path}:{line}: {reason}"), str(raised.value)


def test_an_obj_without_faces_or_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\n")
    with pytest.raises(SceneError, match=rf"^{path}: no faces"):
        read_obj(path)
    with pytest.raises(SceneError, match=rf"^{tmp_path / 'none.obj'}: file not found"):
        read_obj(tmp_path / "none.obj")
    flat = tmp_path / "flat.obj"
    flat.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n")
    with pytest.raises(SceneError, match="flat or degenerate"):
        convexity(read_obj(flat))


def test_write_obj_reads_back_the_same_mesh(tmp_path: Path) -> None:
    mesh = u_mesh()
    write_obj(mesh, tmp_path / "u.obj")
    again = read_obj(tmp_path / "u.obj")
    assert np.array_equal(again.vertices, mesh.vertices) and np.array_equal(again.triangles, mesh.triangles)


# --- convexity and FCL, hand-made shapes -----------------------------------------------------------

def test_convexity_tells_a_cube_from_a_u(tmp_path: Path, cache: Path) -> None:
    path = tmp_path / "cube.obj"
    path.write_text(CUBE)
    assert convexity(read_obj(path)) == pytest.approx(1.0) and is_nearly_convex(read_obj(path))
    u = u_mesh()
    assert u.volume == pytest.approx(2.5)
    assert convexity(u) == pytest.approx(2.5 / 3.0) and not is_nearly_convex(u)


def test_fcl_mesh_keeps_the_notch_the_hull_fills(cache: Path) -> None:
    u = u_mesh()
    probe = fcl.Sphere(0.2)
    in_notch = (1.5, 0.5, 0.8)
    assert not collide(fcl_object(fcl_mesh(u)), fcl_object(probe, in_notch))
    assert collide(fcl_object(fcl_convex_hull(u)), fcl_object(probe, in_notch))
    for geometry in (fcl_mesh(u), fcl_convex_hull(u)):  # a probe across the wall, and one well away
        assert collide(fcl_object(geometry), fcl_object(probe, (0.5, 0.5, 1.1)))
        assert not collide(fcl_object(geometry), fcl_object(probe, (5.0, 0.5, 0.5)))


# --- PyBullet, hand-made shapes --------------------------------------------------------------------

def test_pybullet_static_and_movable_shapes_keep_the_notch_open(client: int, cache: Path) -> None:
    u = u_mesh()
    in_notch, in_wall = (1.5, 0.5, 0.85), (0.5, 0.5, 1.0)  # the probe crosses the top of the left wall
    static = pybullet_static_shape(u, client)
    assert not touches(client, static, 0.0, in_notch) and touches(client, static, 0.0, in_wall)
    movable = pybullet_movable_shape(u, client)
    assert not touches(client, movable, 1.0, in_notch) and touches(client, movable, 1.0, in_wall)
    hull = pybullet.createCollisionShape(pybullet.GEOM_MESH, vertices=u.vertices.tolist(), physicsClientId=client)
    assert touches(client, hull, 1.0, in_notch)  # what a movable body without the decomposition would be


def test_the_decomposition_is_kept_on_disk(client: int, cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    u = u_mesh()
    first = meshes.convex_decomposition(u)
    assert first.parent == cache / "vhacd" and list(first.parent.iterdir()) == [first]
    assert sum(1 for line in first.read_text().splitlines() if line.startswith("o ")) >= 2

    def no_vhacd(*args: object, **kwargs: object) -> None:
        raise AssertionError("V-HACD ran again")

    monkeypatch.setattr(meshes.pybullet, "vhacd", no_vhacd)
    assert meshes.convex_decomposition(u) == first
    assert pybullet_movable_shape(u, client) >= 0


def test_a_nearly_convex_mesh_needs_no_decomposition(tmp_path: Path, client: int, cache: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "cube.obj"
    path.write_text(CUBE)
    monkeypatch.setattr(meshes, "convex_decomposition", lambda mesh: pytest.fail("decomposed a cube"))
    cube = read_obj(path)
    assert touches(client, pybullet_movable_shape(cube, client), 1.0, (0.5, 0.5, 0.5), radius=0.1)
    assert touches(client, pybullet_static_shape(cube, client), 0.0, (0.5, 0.5, 0.5), radius=0.1)


def ring_prism(sides: int, radius: float, height: float = 0.1, hole: float | None = None,
               turn: float = 0.0) -> TriangleMesh:
    """A prism over a regular polygon about the z axis (vertices only matter here), with
    optionally a second, inner ring of the same polygon (a disc's cavity)."""
    radii = [radius] + ([hole] if hole is not None else [])
    vertices = [(r * np.cos(turn + 2 * np.pi * k / sides), r * np.sin(turn + 2 * np.pi * k / sides), z)
                for z in (0.0, height) for r in radii for k in range(sides)]
    return TriangleMesh(vertices=np.array(vertices), triangles=np.array([(0, 1, 2)]), source="prism")


def test_a_fine_polygon_prism_is_a_solid_of_revolution_and_a_box_is_not() -> None:
    assert is_solid_of_revolution(ring_prism(36, 0.07))
    assert is_solid_of_revolution(ring_prism(12, 0.08, hole=0.025))  # the Hanoi discs: 12-gons, 2.7 mm sagitta
    assert not is_solid_of_revolution(ring_prism(6, 0.05))  # sides 6.7 mm inside the circle
    assert not is_solid_of_revolution(ring_prism(4, 0.02 * np.sqrt(2), turn=np.pi / 4))  # a 4 cm square prism
    assert not is_solid_of_revolution(ring_prism(12, 0.08, hole=0.025), tolerance=0.001)


def test_a_ring_off_the_axis_or_of_two_radii_is_no_solid_of_revolution() -> None:
    shifted = ring_prism(36, 0.05)
    moved = TriangleMesh(vertices=shifted.vertices + np.array([0.01, 0.0, 0.0]), triangles=shifted.triangles)
    assert not is_solid_of_revolution(moved)
    oval = ring_prism(36, 0.05)
    squashed = TriangleMesh(vertices=oval.vertices * np.array([1.0, 0.9, 1.0]), triangles=oval.triangles)
    assert not is_solid_of_revolution(squashed)


# --- the benchmark's meshes ----------------------------------------------------------------------

MESH_FOLDERS = ("problem1/hanoi_meshes", "problem2/blocksworld_meshes", "problem3/clutter_meshes")
CONCAVE = {"cylinder1", "cylinder2", "cylinder3", "cylinder4", "cylinder5", "cylinder6", "table_narrow", "table",
           "arena"}


def benchmark_mesh(name: str) -> TriangleMesh:
    for folder in MESH_FOLDERS:
        path = helpers.rss2018_file(folder) / f"{name}.obj"
        if path.is_file():
            return read_obj(path)
    raise AssertionError(f"no mesh {name}")


@pytest.mark.rss2018
@pytest.mark.parametrize("folder", MESH_FOLDERS)
def test_every_benchmark_mesh_reads_and_is_convex_or_not_as_seen(folder: str, cache: Path) -> None:
    paths = sorted(helpers.rss2018_file(folder).glob("*.obj"))
    assert paths
    for path in paths:
        mesh = read_obj(path)
        assert len(mesh.triangles) >= 12
        assert is_nearly_convex(mesh) == (path.stem not in CONCAVE), (path.name, convexity(mesh))


@pytest.mark.rss2018
def test_benchmark_mesh_sizes_as_read_by_hand() -> None:
    for k, radius in zip(range(1, 7), (0.03, 0.04, 0.05, 0.06, 0.07, 0.08)):
        assert benchmark_mesh(f"cylinder{k}").bounds == ((-radius, -radius, 0.0), (radius, radius, 0.125))
    assert benchmark_mesh("rod").bounds == ((-0.015, -0.015, 0.0), (0.015, 0.015, 0.06))


@pytest.mark.rss2018
def test_the_hanoi_discs_alone_are_solids_of_revolution() -> None:
    for folder in MESH_FOLDERS:
        for path in sorted(helpers.rss2018_file(folder).glob("*.obj")):
            assert is_solid_of_revolution(read_obj(path)) == (path.stem.startswith("cylinder") or path.stem == "rod"), \
                path.name
    low, high = benchmark_mesh("cubeA").bounds
    assert np.allclose(np.subtract(high, low), 0.08) and low[2] == pytest.approx(0.000286)
    assert benchmark_mesh("stick_red").bounds == ((-0.02, -0.02, 0.0), (0.02, 0.02, 0.2))
    assert benchmark_mesh("tray_blue").bounds == ((-0.3, 0.0, 0.0), (0.0, 0.3, 0.001))
    assert benchmark_mesh("table_narrow").bounds == ((-0.64, -0.026432, 0.03), (0.04, 0.819394, 0.7653))
    assert benchmark_mesh("table").bounds == ((-0.8, -0.35, 0.01539), (0.704389, 0.35, 0.765))
    assert benchmark_mesh("arena").bounds == ((-2.75, -2.75, -0.2), (2.75, 2.75, 0.2))


@pytest.mark.rss2018
def test_fcl_two_benchmark_cubes_overlapping_and_apart() -> None:
    a, b = fcl_mesh(benchmark_mesh("cubeA")), fcl_mesh(benchmark_mesh("cubeB"))
    assert collide(fcl_object(a), fcl_object(b, (0.05, 0.0, 0.0)))
    assert collide(fcl_object(a), fcl_object(b, (0.0, 0.0, 0.079)))
    assert not collide(fcl_object(a), fcl_object(b, (0.1, 0.0, 0.0)))
    assert not collide(fcl_object(a), fcl_object(b, (0.0, 0.0, 0.081)))


@pytest.mark.rss2018
def test_fcl_a_rod_in_the_disc_cavity_touches_only_the_hull(cache: Path) -> None:
    """A Hanoi disc is a cylinder 6.5 cm high with a cavity 2.5 cm wide and 6.25 cm deep
    underneath (for the peg or the handle of the disc below) and a handle 1.5 cm wide on top."""
    disc = benchmark_mesh("cylinder1")
    rod = fcl.Cylinder(0.005, 0.05)  # 1 cm thick, 5 cm long, centred 3 cm up the cavity's axis
    assert not collide(fcl_object(fcl_mesh(disc)), fcl_object(rod, (0.0, 0.0, 0.03)))
    assert collide(fcl_object(fcl_convex_hull(disc)), fcl_object(rod, (0.0, 0.0, 0.03)))
    assert collide(fcl_object(fcl_mesh(disc)), fcl_object(rod, (0.027, 0.0, 0.03)))  # through the wall
    assert collide(fcl_object(fcl_mesh(disc)), fcl_object(rod, (0.0, 0.0, 0.07)))  # through the cavity's roof


@pytest.mark.rss2018
@pytest.mark.parametrize("name, overlapping", [
    ("hanoi3", set()), ("hanoi4", set()), ("blocksworldC", set()), ("blocksworldH", set()),
    ("clutter", {("stick_blue7", "stick_red11"), ("stick_red9", "stick_red10")}),
])
def test_fcl_which_objects_of_a_scene_overlap_as_the_file_places_them(name: str, overlapping: set) -> None:
    """With the exact meshes the pegs sit in the discs' cavities and each disc's handle in the
    cavity of the one above; only clutter's two pairs of sticks that share a pose overlap."""
    relative = {"hanoi3": "problem1/hanoi_xml/hanoi3.xml", "hanoi4": "problem1/hanoi_xml/hanoi4.xml",
                "clutter": "problem3/clutter.xml"}.get(name, f"problem2/blocksworld_xml/{name}.xml")
    scene = load_benchmark_scene(helpers.rss2018_file(relative))
    shapes = {obj.mesh_path: fcl_mesh(read_obj(obj.mesh_path)) for obj in scene.objects}
    placed = {obj.name: fcl_object(shapes[obj.mesh_path], pose=obj.pose) for obj in scene.objects}
    found = {(a, b) for a, b in itertools.combinations(scene.names, 2) if collide(placed[a], placed[b])}
    assert found == overlapping


@pytest.mark.rss2018
def test_pybullet_the_disc_cavity_stays_open(client: int, cache: Path) -> None:
    disc = benchmark_mesh("cylinder1")
    in_cavity, on_wall = (0.0, 0.0, 0.03), (0.03, 0.0, 0.03)  # the second probe crosses the outside
    static = pybullet_static_shape(disc, client)
    assert not touches(client, static, 0.0, in_cavity, radius=0.01)
    assert touches(client, static, 0.0, on_wall, radius=0.002)
    movable = pybullet_movable_shape(disc, client)
    assert not touches(client, movable, 1.0, in_cavity, radius=0.01)
    assert touches(client, movable, 1.0, on_wall, radius=0.002)


def test_a_cube_is_too_wide_to_straddle_across_its_diagonal_only(tmp_path: Path) -> None:
    """An 80 mm cube in a 100 mm hand: across the faces it fits (80 mm), at 45 degrees the
    closing line crosses 113 mm of it; the margin keeps a borderline case possible."""
    from attachments.robot.grasping import grasp_width, too_wide_to_straddle

    path = tmp_path / "cube.obj"
    path.write_text(CUBE)
    unit = read_obj(path)
    cube = TriangleMesh((unit.vertices - [0.5, 0.5, 0.0]) * 0.08, unit.triangles)
    for yaw, width, too_wide in ((0.0, 0.08, False), (np.pi / 4, 0.08 * np.sqrt(2), True), (np.pi / 2, 0.08, False)):
        tcp = Pose.from_xyz_yaw(0.0, 0.0, 0.06, yaw)
        assert grasp_width(cube, tcp) == pytest.approx(width)
        assert too_wide_to_straddle(cube, tcp, 0.10, 0.005) is too_wide
    assert not too_wide_to_straddle(cube, Pose.from_xyz_yaw(0.0, 0.0, 0.06, np.pi / 4), 0.11, 0.002)
