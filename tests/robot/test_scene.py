"""Scene files load into frozen dataclasses; bad files name file and entry."""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pybullet_data
import pytest

from attachments.robot.scene import RESTING_CLEARANCE, SceneError, load_scene

SCENES = Path(__file__).resolve().parents[2] / "scenes"

DEMO = SCENES / "demo1.toml"
ROBOT_PDDL = SCENES.parent / "pddl" / "robot"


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


# --- every number finite and in range; names whole; through the real command line ----------

NUMBER_LINE = re.compile(r"^(?P<key>[a-z_]+) = (?P<value>\[?-?[0-9.]+.*)$")


def _numeric_lines() -> list[tuple[int, str, str]]:
    """(line index, entry, field) of every line of demo1.toml that holds numbers."""
    found, entry = [], ""
    for index, line in enumerate(DEMO.read_text().splitlines()):
        if line.startswith("["):
            entry = line.strip("[]")
        elif (match := NUMBER_LINE.match(line)) is not None:
            found.append((index, entry, match["key"]))
    return found


NUMERIC_LINES = _numeric_lines()


def test_the_scan_finds_every_kind_of_number() -> None:
    fields = {field for _, _, field in NUMERIC_LINES}
    assert fields == {"finger_open", "base_position", "base_rpy", "home", "center", "size", "radius", "height",
                      "position", "x", "y", "z", "tcp_offset", "approach_distance", "finger_width"}


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "1e9"])
@pytest.mark.parametrize("index, entry, field", NUMERIC_LINES, ids=[f"{e}.{f}" for _, e, f in NUMERIC_LINES])
def test_every_number_must_be_finite_and_sane(tmp_path: Path, index: int, entry: str, field: str, bad: str) -> None:
    """The first number of every numeric field replaced by nan, inf or a billion metres."""
    lines = DEMO.read_text().splitlines()
    lines[index] = re.sub(r"-?[0-9][0-9.]*", bad, lines[index], count=1)
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(SceneError) as error:
        load_scene(path)
    assert str(error.value).startswith(f"{path}: {entry}: field '{field}' must ")


@pytest.mark.parametrize("old, new, message", [
    ('position = [0.60, -0.06]\non = "table"', 'position = [0.60, -0.06]\nyaw = 7.0\non = "table"',
     r"objects\.cup1: field 'yaw' must lie within \+-6\.28319 rad, got 7\.0"),
    ("home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]", "home = [0.0, -0.785, 0.0, -9.0, 0.0, 1.571, 0.785]",
     r"robot\.arms\.left: field 'home' must lie within \+-6\.28319 rad"),
    ("size = [0.80, 1.50, 0.70]", "size = [0.80, 0.0, 0.70]",
     r"tables\.table: field 'size' must be positive and at most 100 m, got \[0\.8, 0\.0, 0\.7\]"),
    ("radius = 0.035", "radius = -0.035", r"objects\.cup1: field 'radius' must be positive"),
    ("finger_open = 0.04", "finger_open = 3.0", r"robot: field 'finger_open' must be positive and at most 0\.5 m"),
])
def test_ranges(tmp_path: Path, old: str, new: str, message: str) -> None:
    with pytest.raises(SceneError, match=message):
        load_scene(_write_variant(tmp_path, old, new))


def test_a_quoted_name_with_a_dot_is_refused_not_cut(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "[tables.table]", '[tables."side.table"]')
    with pytest.raises(SceneError) as error:
        load_scene(path)
    assert str(error.value) == (f'{path}: tables."side.table": the name \'side.table\' is not a plain name '
                                "(use letters, digits, '-' and '_' only)")


def test_a_quoted_name_that_is_plain_keeps_its_whole_name(tmp_path: Path) -> None:
    path = _write_variant(tmp_path, "[regions.red-left]", '[regions."red-left"]')
    assert "red-left" in {region.name for region in load_scene(path).regions}


@pytest.mark.parametrize("where", ["[objects.cup1]", "[grasps.cup.top]", "[robot.arms.left]"])
def test_dotted_names_are_refused_everywhere(tmp_path: Path, where: str) -> None:
    head, _, last = where.strip("[]").rpartition(".")
    path = _write_variant(tmp_path, where, f'[{head}."{last}.x"]')
    with pytest.raises(SceneError, match=rf"{re.escape(head)}\.\"{last}\.x\": the name '{last}\.x' is not a plain"):
        load_scene(path)


def test_a_binary_file_is_a_scene_error(tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    path.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(SceneError, match="not a UTF-8 text file"):
        load_scene(path)


def solve_with_scene(scene: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``tamp solve`` of demo 1 with `scene`, in a fresh process (a crash shows as a signal)."""
    return subprocess.run([sys.executable, "-m", "cli.main", "solve", str(ROBOT_PDDL / "domain.pddl"),
                           str(ROBOT_PDDL / "demo1.pddl"), "--scene", str(scene), "-q"],
                          cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("old, new, entry", [
    ("base_position = [0.0, 0.30, 0.75]", "base_position = [nan, 0.30, 0.75]", "robot.arms.left: field 'base_position'"),
    ("home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]", "home = [0.0, inf, 0.0, -2.356, 0.0, 1.571, 0.785]",
     "robot.arms.left: field 'home'"),
    ("tcp_offset = [0.0, 0.0, 0.075]", "tcp_offset = [0.0, nan, 0.075]", "grasps.cup.top: field 'tcp_offset'"),
    ("center = [0.65, 0.0, 0.35]", "center = [0.65, 0.0, nan]", "tables.table: field 'center'"),
    ("size = [0.80, 1.50, 0.70]", "size = [0.80, inf, 0.70]", "tables.table: field 'size'"),
    ("radius = 0.035", "radius = nan", "objects.cup1: field 'radius'"),
    ("z = 0.70", "z = -inf", "regions.red-left: field 'z'"),
    ("[tables.table]", '[tables."side.table"]', 'tables."side.table": the name \'side.table\' is not a plain name'),
])
def test_bad_numbers_and_names_through_the_command_line(tmp_path: Path, old: str, new: str, entry: str) -> None:
    path = _write_variant(tmp_path, old, new, "scene.toml")
    run = solve_with_scene(path, tmp_path)
    assert run.returncode == 2, (run.returncode, run.stdout, run.stderr)  # not a crash (SIGSEGV is -11)
    assert f"{path}: {entry}" in run.stderr
    assert run.stdout == ""


def test_a_urdf_pybullet_cannot_load_names_the_scene_and_the_urdf_quietly(tmp_path: Path) -> None:
    urdf = tmp_path / "broken.urdf"
    urdf.write_text('<robot name="broken"><link name="base"/><joint name="j" ')  # cut off mid-element
    path = _write_variant(tmp_path, 'urdf = "franka_panda/panda.urdf"', 'urdf = "broken.urdf"', "scene.toml")
    run = solve_with_scene(path, tmp_path)
    assert run.returncode == 2, (run.returncode, run.stdout, run.stderr)
    assert f"{path}: robot: PyBullet cannot load the URDF {urdf}: " in run.stderr
    assert "XML_ERROR" in run.stderr  # PyBullet's reason, passed on
    assert "b3Error" not in run.stdout + run.stderr and "b3Warning" not in run.stdout + run.stderr
    assert "pybullet build time" not in run.stderr
    assert run.stdout == ""


def test_a_good_scene_solves_without_pybullet_chatter(tmp_path: Path) -> None:
    run = solve_with_scene(DEMO, tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "pybullet build time" not in run.stderr and "b3" not in run.stdout
