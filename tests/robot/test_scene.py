"""Scene files load into frozen dataclasses; bad files name file and entry."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pybullet_data
import pytest

from attachments.robot.scene import RESTING_CLEARANCE, SceneError, load_scene

SCENES = Path(__file__).resolve().parents[2] / "scenes"

DEMO = SCENES / "demo1.toml"


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_scene_loads(path: Path) -> None:
    scene = load_scene(path)
    assert scene.robot.hands == ("left", "right")
    assert scene.objects and scene.regions and scene.grasps
    for obj in scene.objects:
        assert scene.grasps_for(obj.kind)


def test_demo1_contents() -> None:
    scene = load_scene(DEMO)
    assert [o.name for o in scene.objects] == ["cup1", "cup2"]
    assert {r.name for r in scene.regions} == {"red-left", "green-right", "grey-front"}
    cup1 = scene.object("cup1")
    assert cup1.kind == "cup" and cup1.radius == pytest.approx(0.035)
    assert cup1.initial_pose.z == pytest.approx(scene.tables[0].top_z + RESTING_CLEARANCE)
    assert scene.grasp("cup", "top").approach_distance == pytest.approx(0.10)
    assert len(scene.robot.arm("left").home) == 7


def test_scene_values_are_frozen() -> None:
    scene = load_scene(DEMO)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.objects[0].radius = 1.0  # type: ignore[misc]


def test_scene_error_is_a_value_error() -> None:
    assert issubclass(SceneError, ValueError)


def _write_variant(tmp_path: Path, old: str, new: str, name: str = "p1.toml") -> Path:
    text = DEMO.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def test_missing_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    with pytest.raises(SceneError, match=f"^{path}: file not found$"):
        load_scene(path)


def test_malformed_toml_names_the_file(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "[objects.cup1]", "[objects.cup1")
    with pytest.raises(SceneError, match=f"^{path}: malformed TOML"):
        load_scene(path)


def test_missing_field_names_file_and_entry(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "radius = 0.035\n", "")
    with pytest.raises(SceneError) as error:
        load_scene(path)
    assert str(error.value) == f"{path}: objects.cup1: missing field 'radius'"


def test_relative_path_is_reported_as_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "scenes").mkdir()
    _write_variant(tmp_path / "scenes", "radius = 0.035\n", "")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SceneError) as error:
        load_scene("scenes/p1.toml")
    assert str(error.value) == "scenes/p1.toml: objects.cup1: missing field 'radius'"


def test_wrong_type_names_the_field(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "height = 0.10", 'height = "tall"')
    with pytest.raises(SceneError, match=r"objects\.cup1: field 'height' must be a number"):
        load_scene(path)


def test_bad_vector_length(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]", "home = [0.0]")
    with pytest.raises(SceneError, match=r"robot\.arms\.left: field 'home' must be a list of 7 numbers"):
        load_scene(path)


def test_region_bounds_must_be_ordered(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "x = [0.35, 0.65]", "x = [0.65, 0.35]")
    with pytest.raises(SceneError, match=r"regions\.red-left: field 'x' must be \[low, high\]"):
        load_scene(path)


def test_unknown_support_surface(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, 'on = "table"', 'on = "shelf"')
    with pytest.raises(SceneError, match=r"objects\.cup1: field 'on' names 'shelf'"):
        load_scene(path)


def test_object_kind_without_grasps(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, 'kind = "cup"', 'kind = "mug"')
    with pytest.raises(SceneError, match=r"objects\.cup1: no grasp set for kind 'mug'"):
        load_scene(path)


def test_region_must_lie_on_a_surface(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "z = 0.70", "z = 0.75")
    with pytest.raises(SceneError, match=r"regions\.red-left: no table or obstacle top at z = 0\.75"):
        load_scene(path)


def test_object_must_stand_on_its_support(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "position = [0.60, -0.06]", "position = [0.60, -0.80]")
    with pytest.raises(SceneError, match=r"objects\.cup1: footprint at \(0\.6, -0\.8\) .* is not on top of 'table'"):
        load_scene(path)


def test_grasp_wider_than_the_open_hand(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "finger_width = 0.07", "finger_width = 0.09")
    with pytest.raises(SceneError, match=r"grasps\.cup\.top: finger_width 0\.09 is wider than the open hand"):
        load_scene(path)


def test_duplicate_names(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "[obstacles.torso]", "[obstacles.table]")
    with pytest.raises(SceneError, match="name 'table' is used twice"):
        load_scene(path)


def test_missing_urdf(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, 'urdf = "franka_panda/panda.urdf"', 'urdf = "franka_panda/nope.urdf"')
    with pytest.raises(SceneError, match=f"^{path}: robot: URDF 'franka_panda/nope.urdf' not found"):
        load_scene(path)


def test_missing_mesh(tmp_path: Path) -> None:
    robot_dir = tmp_path / "robot"
    robot_dir.mkdir()
    source = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
    shutil.copytree(source.parent / "meshes", robot_dir / "meshes")
    (robot_dir / "meshes" / "collision" / "link3.obj").unlink()
    shutil.copy(source, robot_dir / "panda.urdf")
    path = _write_variant(tmp_path, 'urdf = "franka_panda/panda.urdf"', 'urdf = "robot/panda.urdf"')
    with pytest.raises(SceneError, match=r"robot: URDF panda\.urdf: mesh 'package://meshes/collision/link3\.obj' not found"):
        load_scene(path)
