"""RA-L 2018 benchmark scenes (XML) load into frozen dataclasses; bad files name file, element
and reason.

The first half writes small scenes by hand; the second reads every scene the benchmark
ships (marked ``rss2018``: --rss2018 DIR or TAMP_RSS2018, else skipped saying so) and checks
facts read off the files by hand.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

import helpers
from attachments.robot.pose import Pose, quaternion_angle, quaternion_from_axis_angle, rotate_vector
from attachments.robot.scene import SceneError
from attachments.robot.scene_xml import (BenchmarkScene, load_benchmark_scene, mesh_folders, pose_on_support,
                                         resting_on, support_tree, world_poses)

IDENTITY_3X4 = "1 0 0 0  0 1 0 0  0 0 1 0"
BOX_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"


def obj_xml(name: str, pose: str = IDENTITY_3X4, geom: str = "box.obj", moveable: str = "false",
            extra: str = "") -> str:
    return (f"<obj><name>{name}</name><geom>{geom}</geom><pose>{pose}</pose>"
            f"<moveable>{moveable}</moveable>{extra}</obj>")


def write_scene(tmp_path: Path, objects: str, robots: str = "", name: str = "scene.xml") -> Path:
    """A scene in tmp_path/problem/scene_xml/ whose box.obj sits in tmp_path/problem/meshes/,
    the benchmark's layout (the mesh folder beside the XML's folder)."""
    meshes = tmp_path / "problem" / "meshes"
    meshes.mkdir(parents=True, exist_ok=True)
    (meshes / "box.obj").write_text(BOX_OBJ)
    folder = tmp_path / "problem" / "scene_xml"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(f"<problem>\n<objects>\n{objects}\n</objects>\n{robots}\n</problem>\n")
    return path


GOOD_OBJECTS = "\n".join([
    obj_xml("table", pose="0 -1 0 1  1 0 0 2  0 0 1 3", extra=(
        "<sssp><!-- a rectangle --><xmin>-0.5</xmin><xmax>0.5</xmax><ymin>-0.25</ymin><ymax>0.25</ymax>"
        "<zmin>0.7</zmin><zmax>0.7</zmax></sssp><attachments><name>cube</name></attachments>")),
    obj_xml("cube", pose="1 0 0 1  0 1 0 2  0 0 1 3.7", moveable="true", extra=(
        "<grasps><gc type='top'><template>0 0 -1 0  0 -1 0 0  -1 0 0 0.06</template><axis>0 0 2</axis></gc>"
        "<gc type='side'><template>" + IDENTITY_3X4 + "</template><axis>1 0 0</axis></gc></grasps>"
        "<sop><template>1 0 0 0 1 0 0 0 1</template><axis>0 0 1</axis><distance>0.25</distance></sop>"
        "<sssp><xmin>0</xmin><xmax>0</xmax><ymin>0</ymin><ymax>0</ymax><zmin>0.08</zmin><zmax>0.08</zmax></sssp>"
        "<attachments><name>lid</name></attachments>")),
    obj_xml("lid", pose="1 0 0 1  0 1 0 2  0 0 1 3.78", moveable="true"),
])
GOOD_ROBOT = ("<robots><robot><name>pr2</name><urdf>models/pr2.urdf</urdf><basepose>" + IDENTITY_3X4 +
              "</basepose><movebase>false</movebase><torso>0.1</torso>"
              "<left_arm>0.5 0 0 -0.16 0 -0.11 0</left_arm><right_arm>-0.5 0 0 -0.16 0 -0.11 0</right_arm>"
              "</robot></robots>")


def good_scene(tmp_path: Path) -> BenchmarkScene:
    return load_benchmark_scene(write_scene(tmp_path, GOOD_OBJECTS, GOOD_ROBOT))


def close(a: tuple[float, ...], b: tuple[float, ...], tolerance: float = 1e-9) -> bool:
    return all(abs(x - y) <= tolerance for x, y in zip(a, b, strict=True))


# --- hand-written scenes: good ------------------------------------------------------------------

def test_a_good_scene_reads_every_element(tmp_path: Path) -> None:
    scene = good_scene(tmp_path)
    assert scene.name == "scene" and scene.names == ("table", "cube", "lid")
    table, cube = scene.object("table"), scene.object("cube")
    assert table.mesh_name == "box.obj" and table.mesh_path == tmp_path / "problem" / "meshes" / "box.obj"
    assert table.pose.position == (1.0, 2.0, 3.0)
    # 0 -1 0 / 1 0 0 / 0 0 1 turns x onto y: a quarter turn about z.
    assert quaternion_angle(table.pose.orientation, quaternion_from_axis_angle((0, 0, 1), math.pi / 2)) < 1e-6
    assert not table.moveable and cube.moveable
    assert table.grasps == () and table.placements == () and table.attachments == ("cube",)
    (region,) = table.supports
    assert region.low == (-0.5, -0.25, 0.7) and region.high == (0.5, 0.25, 0.7) and not region.is_point
    top, side = cube.grasps
    assert top.kind == "top" and side.kind == "side"
    assert top.tcp.position == (0.0, 0.0, 0.06)
    assert close(rotate_vector(top.tcp.orientation, (1.0, 0.0, 0.0)), (0.0, 0.0, -1.0))  # gripper x points down
    assert top.axis == (0.0, 0.0, 1.0)  # normalised from 0 0 2
    assert side.tcp == Pose() and side.axis == (1.0, 0.0, 0.0)
    (sop,) = cube.placements
    assert sop.rotation == (0.0, 0.0, 0.0, 1.0) and sop.axis == (0.0, 0.0, 1.0) and sop.distance == 0.25
    assert cube.supports[0].is_point and cube.attachments == ("lid",)
    assert [obj.name for obj in scene.moveable_objects] == ["cube", "lid"]
    assert [obj.name for obj in scene.fixed_objects] == ["table"]


def test_the_suggested_robot(tmp_path: Path) -> None:
    robot = good_scene(tmp_path).robot
    assert robot is not None
    assert (robot.name, robot.urdf, robot.base, robot.move_base, robot.torso) == (
        "pr2", "models/pr2.urdf", Pose(), False, 0.1)
    assert robot.left_arm == (0.5, 0.0, 0.0, -0.16, 0.0, -0.11, 0.0) and robot.right_arm[0] == -0.5
    assert load_benchmark_scene(write_scene(tmp_path / "bare", obj_xml("a"))).robot is None


def test_values_are_frozen(tmp_path: Path) -> None:
    scene = good_scene(tmp_path)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.objects[0].moveable = True  # type: ignore[misc]


def test_a_rotation_printed_with_three_decimals_is_accepted_as_the_nearest_rotation(tmp_path: Path) -> None:
    pose = "0.707 -0.707 0 0  0.707 0.707 0 0  0 0 1 0"
    scene = load_benchmark_scene(write_scene(tmp_path, obj_xml("a", pose=pose)))
    quaternion = scene.object("a").pose.orientation
    assert abs(math.sqrt(sum(c * c for c in quaternion)) - 1.0) < 1e-12
    assert quaternion_angle(quaternion, quaternion_from_axis_angle((0, 0, 1), math.pi / 4)) < 1e-3


def test_support_tree_and_what_rests_on_what(tmp_path: Path) -> None:
    scene = good_scene(tmp_path)
    assert support_tree(scene) == {"table": None, "cube": "table", "lid": "cube"}
    assert resting_on(scene, "table") == ("cube", "lid")
    assert resting_on(scene, "cube") == ("lid",) and resting_on(scene, "lid") == ()
    # The table is turned a quarter about z at (1, 2, 3); the cube's frame is at (1, 2, 3.7).
    on_table = pose_on_support(scene, "cube")
    assert on_table is not None and close(on_table.position, (0.0, 0.0, 0.7))
    assert region_holds(scene, "table", on_table.position)
    assert pose_on_support(scene, "table") is None


def region_holds(scene: BenchmarkScene, support: str, point: tuple[float, float, float],
                 tolerance: float = 1e-9) -> bool:
    return any(region.contains(point, tolerance) for region in scene.object(support).supports)


def test_world_poses_move_what_rests_on_a_moved_object(tmp_path: Path) -> None:
    scene = good_scene(tmp_path)
    unmoved = world_poses(scene)
    assert {name: pose.position for name, pose in unmoved.items()} == {
        name: scene.object(name).pose.position for name in scene.names}
    moved = world_poses(scene, {"cube": Pose((5.0, 5.0, 1.0))})
    assert moved["cube"].position == (5.0, 5.0, 1.0) and moved["table"] == unmoved["table"]
    assert close(moved["lid"].position, (5.0, 5.0, 1.08))
    # Turning the table half round about z carries the cube and the lid round its axis (x = 1, y = 2).
    table = scene.object("table").pose
    turned = world_poses(scene, {"table": Pose(table.position, quaternion_from_axis_angle((0, 0, 1), -math.pi / 2))})
    assert close(turned["lid"].position, (1.0, 2.0, 3.78))
    shifted = world_poses(scene, {"table": table.translated(0.5, 0.0, 0.0)})
    assert close(shifted["lid"].position, (1.5, 2.0, 3.78))
    with pytest.raises(KeyError, match="no object 'ghost'"):
        world_poses(scene, {"ghost": Pose()})


def test_region_world_bounds_follow_the_pose(tmp_path: Path) -> None:
    table = good_scene(tmp_path).object("table")
    low, high = table.supports[0].world_bounds(table.pose)
    assert close(low, (0.75, 1.5, 3.7)) and close(high, (1.25, 2.5, 3.7))  # x and y swapped by the turn


# --- hand-written scenes: where meshes are found -------------------------------------------------

def test_meshes_are_found_beside_the_xml_first_then_below_it_then_beside_its_folder(tmp_path: Path) -> None:
    path = write_scene(tmp_path, obj_xml("a"))
    levels = mesh_folders(path)
    assert levels[0] == [path.parent] and levels[2] == [tmp_path / "problem" / "meshes"]
    (path.parent / "local_meshes").mkdir()
    (path.parent / "local_meshes" / "box.obj").write_text(BOX_OBJ)
    assert load_benchmark_scene(path).objects[0].mesh_path == path.parent / "local_meshes" / "box.obj"
    (path.parent / "box.obj").write_text(BOX_OBJ)
    assert load_benchmark_scene(path).objects[0].mesh_path == path.parent / "box.obj"


def test_a_mesh_in_two_folders_of_one_level_is_ambiguous(tmp_path: Path) -> None:
    path = write_scene(tmp_path, obj_xml("a"))
    (tmp_path / "problem" / "more_meshes").mkdir()
    (tmp_path / "problem" / "more_meshes" / "box.obj").write_text(BOX_OBJ)
    with pytest.raises(SceneError, match=r"obj 'a' / geom: mesh 'box.obj' is in more than one folder"):
        load_benchmark_scene(path)


# --- hand-written scenes: errors ------------------------------------------------------------------

ROTATION = "0 0 -1 0  0 -1 0 0  -1 0 0 0.06"
BAD_SCENES = {
    "duplicate name": (obj_xml("a") + obj_xml("a"), "obj 'a'", "the name 'a' is used by an earlier object too"),
    "pose count": (obj_xml("a", pose="1 0 0 0 0 1 0 0 0 0 1"), "obj 'a' / pose", "expected 12 numbers, got 11"),
    "pose word": (obj_xml("a", pose="1 0 0 x 0 1 0 0 0 0 1 0"), "obj 'a' / pose", "expected 12 numbers, got '1 0 0 x"),
    "pose nan": (obj_xml("a", pose="1 0 0 nan 0 1 0 0 0 0 1 0"), "obj 'a' / pose", "numbers must be finite"),
    "pose inf": (obj_xml("a", pose="1 0 0 1e999 0 1 0 0 0 0 1 0"), "obj 'a' / pose", "numbers must be finite"),
    "scaled": (obj_xml("a", pose="1.1 0 0 0 0 1 0 0 0 0 1 0"), "obj 'a' / pose",
               "not a rotation: R^T R differs from the identity by 0.21"),
    "reflection": (obj_xml("a", pose="-1 0 0 0 0 1 0 0 0 0 1 0"), "obj 'a' / pose",
                   "not a rotation: the determinant is negative"),
    "two poses": (obj_xml("a", extra="<pose>" + IDENTITY_3X4 + "</pose>"), "obj 'a'", "more than one <pose>"),
    "no name": ("<obj><geom>box.obj</geom></obj>", "obj #1", "missing <name>"),
    "empty name": ("<obj><name> </name></obj>", "obj #1 / name", "empty (expected a value)"),
    "no geom": ("<obj><name>a</name><pose>" + IDENTITY_3X4 + "</pose></obj>", "obj 'a'", "missing <geom>"),
    "mesh missing": (obj_xml("a", geom="nowhere.obj"), "obj 'a' / geom", "mesh 'nowhere.obj' not found (looked in "),
    "moveable word": (obj_xml("a", moveable="yes"), "obj 'a' / moveable", "expected true or false, got 'yes'"),
    "unknown element": (obj_xml("a", extra="<colour>red</colour>"), "obj 'a'", "unknown element <colour>"),
    "gc without type": (obj_xml("a", extra="<grasps><gc><template>" + ROTATION + "</template><axis>0 0 1</axis>"
                                          "</gc></grasps>"), "obj 'a' / grasps / gc", "missing the attribute type"),
    "gc template": (obj_xml("a", extra="<grasps><gc type='top'><template>1 1 0 0 0 1 0 0 0 0 1 0</template>"
                                      "<axis>0 0 1</axis></gc></grasps>"),
                    "obj 'a' / grasps / gc / template", "not a rotation"),
    "second gc axis": (obj_xml("a", extra="<grasps><gc type='top'><template>" + ROTATION + "</template><axis>0 0 1"
                                         "</axis></gc><gc type='side'><template>" + ROTATION + "</template><axis>0 0 0"
                                         "</axis></gc></grasps>"),
                       "obj 'a' / grasps / gc #2 / axis", "the axis must not be the zero vector"),
    "sop count": (obj_xml("a", extra="<sop><template>1 0 0 0 1 0 0 0</template><axis>0 0 1</axis>"
                                    "<distance>0</distance></sop>"), "obj 'a' / sop / template",
                  "expected 9 numbers, got 8"),
    "sop distance": (obj_xml("a", extra="<sop><template>1 0 0 0 1 0 0 0 1</template><axis>0 0 1</axis></sop>"),
                     "obj 'a' / sop", "missing <distance>"),
    "sssp order": (obj_xml("a", extra="<sssp><xmin>1</xmin><xmax>0</xmax><ymin>0</ymin><ymax>0</ymax><zmin>0</zmin>"
                                     "<zmax>0</zmax></sssp>"), "obj 'a' / sssp", "xmin 1 is greater than xmax 0"),
    "sssp missing": (obj_xml("a", extra="<sssp><xmin>0</xmin><xmax>0</xmax><ymin>0</ymin><ymax>0</ymax><zmin>0</zmin>"
                                       "</sssp>"), "obj 'a' / sssp", "missing <zmax>"),
    "attachment unknown": (obj_xml("a", extra="<attachments><name>ghost</name></attachments>"),
                           "obj 'a' / attachments", "names 'ghost', which is no object of this scene"),
    "attachment self": (obj_xml("a", extra="<attachments><name>a</name></attachments>"),
                        "obj 'a' / attachments", "'a' cannot rest on itself"),
    "two supports": (obj_xml("a", extra="<attachments><name>c</name></attachments>") +
                     obj_xml("b", extra="<attachments><name>c</name></attachments>") + obj_xml("c"),
                     "obj 'b' / attachments", "'c' already rests on 'a'"),
    "cycle": (obj_xml("x", extra="<attachments><name>a</name></attachments>") +
              obj_xml("a", extra="<attachments><name>b</name></attachments>") +
              obj_xml("b", extra="<attachments><name>x</name></attachments>"),
              "obj 'b' / attachments", "attachment cycle: 'x' rests on 'b' rests on 'a' rests on 'x'"),
    "no objects": ("", "objects", "no <obj>"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_a_bad_scene_names_file_element_and_reason(tmp_path: Path, case: str) -> None:
    objects, element, reason = BAD_SCENES[case]
    path = write_scene(tmp_path, objects)
    with pytest.raises(SceneError) as raised:
        load_benchmark_scene(path)
    assert str(raised.value).startswith(f"{path}: {element}: {reason}"), str(raised.value)


@pytest.mark.parametrize("robot, element, reason", [
    ("<robot><name>pr2</name><urdf>pr2.urdf</urdf><basepose>1 0 0</basepose></robot>", "robot 'pr2' / basepose",
     "expected 12 numbers, got 3"),
    ("<robot><name>pr2</name><basepose>" + IDENTITY_3X4 + "</basepose></robot>", "robot 'pr2'", "missing <urdf>"),
    ("<robot><name>pr2</name><urdf>u</urdf><basepose>" + IDENTITY_3X4 + "</basepose><torso>a</torso></robot>",
     "robot 'pr2' / torso", "expected 1 number, got 'a'"),
    ("<robot><name>pr2</name><urdf>u</urdf><basepose>" + IDENTITY_3X4 + "</basepose><left_arm></left_arm></robot>",
     "robot 'pr2' / left_arm", "expected numbers, got 0"),
    ("<robot><name>pr2</name><urdf>u</urdf><basepose>" + IDENTITY_3X4 + "</basepose><base>0</base></robot>",
     "robot 'pr2'", "unknown element <base>"),
    ("<robot><urdf>u</urdf></robot>", "robot", "missing <name>"),
    ("<robot/><robot/>", "robots", "more than one <robot>"),
])
def test_a_bad_robot_names_file_element_and_reason(tmp_path: Path, robot: str, element: str, reason: str) -> None:
    path = write_scene(tmp_path, obj_xml("a"), f"<robots>{robot}</robots>")
    with pytest.raises(SceneError) as raised:
        load_benchmark_scene(path)
    assert str(raised.value).startswith(f"{path}: {element}: {reason}"), str(raised.value)


def test_files_that_are_no_scene(tmp_path: Path) -> None:
    missing = tmp_path / "missing.xml"
    with pytest.raises(SceneError, match=f"^{missing}: file not found$"):
        load_benchmark_scene(missing)
    broken = tmp_path / "broken.xml"
    broken.write_text("<problem>\n  <objects>\n</problem>\n")
    with pytest.raises(SceneError, match=rf"^{broken}: line 3, column 3: malformed XML: mismatched tag"):
        load_benchmark_scene(broken)
    other = tmp_path / "other.xml"
    other.write_text("<robot/>")
    with pytest.raises(SceneError, match=f"^{other}: robot: the root element must be <problem>"):
        load_benchmark_scene(other)
    with pytest.raises(SceneError, match=f"^{tmp_path}: is a folder"):
        load_benchmark_scene(tmp_path)


def test_scene_errors_are_input_errors() -> None:
    """SceneError is what the robot package turns into an input error (exit 2)."""
    assert issubclass(SceneError, ValueError)


# --- the shipped benchmark scenes --------------------------------------------------------------

SCENES = {
    "hanoi3": "problem1/hanoi_xml/hanoi3.xml",
    "hanoi4": "problem1/hanoi_xml/hanoi4.xml",
    **{f"blocksworld{letter}": f"problem2/blocksworld_xml/blocksworld{letter}.xml" for letter in "CDEFGH"},
    "clutter": "problem3/clutter.xml",
}


def shipped(name: str) -> BenchmarkScene:
    return load_benchmark_scene(helpers.rss2018_file(SCENES[name]))


@pytest.mark.rss2018
def test_the_benchmark_ships_exactly_these_scenes() -> None:
    root = helpers.rss2018_file("SOURCES.md").parent
    assert sorted(str(path.relative_to(root)) for path in root.rglob("*.xml")) == sorted(SCENES.values())


@pytest.mark.rss2018
@pytest.mark.parametrize("name", sorted(SCENES))
def test_every_shipped_scene_loads(name: str) -> None:
    scene = shipped(name)
    for obj in scene.objects:
        assert obj.mesh_path.is_file() and obj.mesh_path.parent.name.endswith("_meshes")
        assert abs(math.sqrt(sum(c * c for c in obj.pose.orientation)) - 1.0) < 1e-12
        # Every object stands upright: its z axis is the world's.
        assert close(rotate_vector(obj.pose.orientation, (0.0, 0.0, 1.0)), (0.0, 0.0, 1.0))
        if obj.moveable:
            assert len(obj.grasps) == 1 and len(obj.placements) == 1
            assert obj.placements[0].rotation == (0.0, 0.0, 0.0, 1.0) and obj.placements[0].distance == 0.0
            assert obj.grasps[0].axis == obj.placements[0].axis == (0.0, 0.0, 1.0)
        else:
            assert obj.grasps == () and obj.placements == ()
    robot = scene.robot
    assert robot is not None and (robot.name, robot.urdf, robot.move_base, robot.torso) == (
        "pr2", "models/pr2.urdf", False, 0.1)
    assert robot.left_arm == (0.5, 0.0, 0.0, -0.16, 0.0, -0.11, 0.0)
    assert robot.right_arm == (-0.5, 0.0, 0.0, -0.16, 0.0, -0.11, 0.0)
    for child, below in support_tree(scene).items():
        if below is not None:  # an attached object's frame lies in its support's region (Hanoi: 1 mm above)
            offset = pose_on_support(scene, child)
            assert offset is not None and region_holds(scene, below, offset.position, tolerance=1.5e-3)


@pytest.mark.rss2018
@pytest.mark.parametrize("discs", [3, 4])
def test_hanoi_discs_stack_on_peg1_smallest_on_top(discs: int) -> None:
    scene = shipped(f"hanoi{discs}")
    names = [f"disc{k}" for k in range(1, discs + 1)]
    assert scene.names == (*names, "table", "peg1", "peg2", "peg3")
    support = support_tree(scene)
    assert [support[name] for name in names] == [*names[1:], None]  # disc1 on disc2 on ... on the largest
    assert resting_on(scene, names[-1]) == tuple(names[:-1])
    # No attachment puts the largest disc on peg1: the poses do (its frame is the peg's).
    assert scene.object(names[-1]).pose == scene.object("peg1").pose
    assert [scene.object(f"peg{k}").pose.position for k in (1, 2, 3)] == [
        (0.75, 0.075, 0.1), (0.85, 0.0, 0.1), (0.75, -0.075, 0.1)]
    heights = [scene.object(name).pose.position[2] for name in reversed(names)]
    assert heights == pytest.approx([0.1 + 0.066 * k for k in range(discs)])
    for name in names:
        disc = scene.object(name)
        assert disc.mesh_name == f"cylinder{name[-1]}.obj" and disc.moveable
        assert disc.grasps[0].kind == "side" and disc.grasps[0].tcp == Pose((0.0, 0.0, 0.12))
        assert [(r.low, r.high) for r in disc.supports] == ([] if name == "disc1" else [((0, 0, 0.065),) * 2])
    table = scene.object("table")
    assert table.mesh_name == "table_narrow.obj" and table.pose == Pose((0.9, -0.4, -0.67))
    assert [(r.low, r.high) for r in table.supports] == [((-0.58, 0.1, 0.78), (-0.1, 0.73, 0.78))]
    assert all(scene.object(f"peg{k}").supports[0].is_point for k in (1, 2, 3))
    assert scene.robot is not None and scene.robot.base == Pose((0.0, 0.0, -0.67))


@pytest.mark.rss2018
def test_hanoi_moving_the_largest_disc_carries_the_stack() -> None:
    scene = shipped("hanoi3")
    peg3 = scene.object("peg3").pose
    poses = world_poses(scene, {"disc3": peg3})
    assert poses["disc3"] == peg3
    assert close(poses["disc2"].position, (0.75, -0.075, 0.166)) and close(poses["disc1"].position, (0.75, -0.075, 0.232))


@pytest.mark.rss2018
@pytest.mark.parametrize("letter", "CDEFGH")
def test_blocksworld_blocks_stand_in_towers_without_attachments(letter: str) -> None:
    scene = shipped(f"blocksworld{letter}")
    blocks = [f"block_{c}" for c in "abcdefgh"[: "CDEFGH".index(letter) + 3]]
    assert scene.names == ("blue_tray", "red_tray", *blocks, "table", "table_ceiling")
    assert all(parent is None for parent in support_tree(scene).values())
    for name in blocks:
        block = scene.object(name)
        assert block.mesh_name == f"cube{name[-1].upper()}.obj"
        assert block.grasps[0].kind == "top" and block.grasps[0].tcp.position == (0.0, 0.0, 0.06)
        assert close(rotate_vector(block.grasps[0].tcp.orientation, (1.0, 0.0, 0.0)), (0.0, 0.0, -1.0))
        assert [(r.low, r.high) for r in block.supports] == [((0, 0, 0.08),) * 2]
    # Towers 8.5 cm apart in height: b, d, f, h on the blue tray; c, e, g on the red one; a alone on the table.
    on_blue = [name for name in blocks if name[-1] in "bdfh"]
    on_red = [name for name in blocks if name[-1] in "ceg"]
    for tower, base_z, region in ((on_blue, -0.2, "blue_tray"), (on_red, -0.65, "red_tray")):
        low, high = scene.object(region).supports[0].world_bounds(scene.object(region).pose)
        for level, name in enumerate(tower):
            x, y, z = scene.object(name).pose.position
            assert z == pytest.approx(base_z + 0.085 * level)
            assert low[0] <= x <= high[0] and low[1] <= y <= high[1]
    table = scene.object("table")
    assert table.pose == Pose((0.9, -0.4, -0.97))
    low, high = table.supports[0].world_bounds(table.pose)
    assert close(low, (0.32, -0.3, -0.19)) and close(high, (0.8, 0.33, -0.19))
    assert scene.object("block_a").pose.position == (0.6, -0.1, -0.195)
    assert scene.object("table_ceiling").pose == Pose((0.95, -0.43, 0.33))
    assert scene.object("table_ceiling").supports == ()
    assert scene.robot is not None and scene.robot.base == Pose((0.1, 0.0, -1.67))


@pytest.mark.rss2018
def test_clutter_sticks_rest_on_tables_one_and_two() -> None:
    scene = shipped("clutter")
    sticks = [f"stick_{colour}{k}" for colour, count in (("blue", 7), ("green", 7), ("red", 14))
              for k in range(1, count + 1)]
    assert scene.names == (*sticks, "table1", "table2", "table3", "table4", "arena")
    support = support_tree(scene)
    table1 = {f"stick_blue{k}" for k in (1, 2, 3)} | {f"stick_green{k}" for k in (1, 2, 3, 4)} | {
        f"stick_red{k}" for k in range(1, 8)}
    assert {name for name in sticks if support[name] == "table1"} == table1
    assert {name for name in sticks if support[name] == "table2"} == set(sticks) - table1
    assert resting_on(scene, "table3") == resting_on(scene, "table4") == ()
    for name in sticks:
        assert scene.object(name).pose.position[2] == 0.767 and scene.object(name).grasps[0].kind == "side"
    # Tables 1 and 2 are turned a quarter about z, 3 and 4 are not; all regions 1.5 m x 0.7 m at 0.767.
    bounds = {f"table{k}": scene.object(f"table{k}").supports[0].world_bounds(scene.object(f"table{k}").pose)
              for k in (1, 2, 3, 4)}
    assert close(bounds["table1"][0], (1.85, -0.75, 0.767)) and close(bounds["table1"][1], (2.55, 0.75, 0.767))
    assert close(bounds["table2"][0], (-2.55, -0.75, 0.767)) and close(bounds["table2"][1], (-1.85, 0.75, 0.767))
    assert close(bounds["table3"][0], (-0.75, 1.85, 0.767)) and close(bounds["table4"][1], (0.75, -1.85, 0.767))
    # Two pairs of sticks share one pose in the file (they overlap; a planner must part them or refuse).
    by_position: dict[tuple[float, float, float], list[str]] = {}
    for name in sticks:
        by_position.setdefault(scene.object(name).pose.position, []).append(name)
    assert sorted(names for names in by_position.values() if len(names) > 1) == [
        ["stick_blue7", "stick_red11"], ["stick_red9", "stick_red10"]]
    assert scene.object("arena").pose == Pose((0.0, 0.0, 0.2)) and scene.object("arena").supports == ()
