"""Smoke tests of scripts/table1.py and scripts/both_hands.py without running the planner.

The scripts are measured by hand (minutes of runs); these tests only check what can go
wrong silently: the argument parsing, the table and verdicts printed from saved runs, and
the two-hand variant written from a one-hand problem.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _script(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"scripts_{name}", ROOT / "scripts" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


table1 = _script("table1")
both_hands = _script("both_hands")


def _run(wall: float, planning: float, conf: int, fail: int, status: str = "solved") -> dict:
    return {"seed": 1, "exit_code": 0, "status": status, "wall_time": wall,
            "geometry": {"conf": conf, "fail_conf": fail, "planning_time": planning, "plans": 6, "sym_bt": 0,
                         "acts": 6, "attachment_time": planning, "conf_bt": 0, "fail_conf_bt": 0}}


def test_table1_load_prints_both_modes_the_paper_and_the_verdicts(tmp_path: Path, capsys) -> None:
    saved = [
        {"problem": "P3", "picks": 6, "places": 60, "mode": "informed",
         "runs": [_run(2.5, 0.5, 20, 40), _run(2.7, 0.6, 20, 40), _run(9.0, 0.7, 20, 40)]},
        {"problem": "P3", "picks": 6, "places": 60, "mode": "chronological", "runs": [_run(30.0, 28.0, 300, 1500)]},
        # saved before the modes existed: read as informed, no whole-process time
        {"problem": "P3", "picks": 2, "places": 60, "runs": [_run(1.0, 0.9, 100, 900)]},
    ]
    path = tmp_path / "runs.json"
    path.write_text(json.dumps(saved))
    for run in saved[2]["runs"]:
        del run["wall_time"]
    path.with_name("old.json").write_text(json.dumps(saved[2:]))
    assert table1.main(["--load", str(path), "--problems", "P3"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    row = next(line for line in lines if line.startswith("P3       6 x 60"))
    # medians 2.7 s process, 0.6 s planning, 60 calls; paper/5 = 0.82 s is below the start-up 2.1 s
    assert " 2.700 " in row and " 0.600 " in row and " 60 " in row
    assert "ok 0.600 <= 0.821 s (planning; start-up 2.100 s)" in row
    assert "ok 60 <= 1284.1" in row
    assert "ok 30.0 >= 20" in row
    assert any("chronological" in line and " 1800 " in line for line in lines)
    assert sum("paper" in line for line in lines) == 3  # every P3 row, run or not
    assert "not run" in out  # P3 16 x 120
    assert table1.main(["--load", str(path.with_name("old.json")), "--problems", "P3", "--markdown"]) == 0
    markdown = capsys.readouterr().out
    assert "| P3 | 2 x 60 | informed | - | 0.900 | 1000 |" in markdown
    assert "MISS 1000 > 481.4" in markdown


def test_table1_ratio_miss_and_time_rule(tmp_path: Path) -> None:
    row = next(r for r in table1.PAPER if r.key == ("P4", 6, 60))
    informed = table1.Measured("P4", 6, 60, "informed", [table1.Run(**_run(4.0, 2.0, 100, 400))])
    chrono = table1.Measured("P4", 6, 60, "chronological", [table1.Run(**_run(200.0, 198.0, 1000, 8000))])
    # paper/5 = 3.02 s is above the start-up 2 s: the process is held to min(3.02, 3) = 3 s
    assert table1.time_verdict(row, informed) == "MISS 4.000 > 3.000 s (process)"
    assert table1.ratio_verdict(row, informed, chrono) == "MISS 18.0 < 20"
    assert table1.ratio_verdict(row, informed, None) == "unchecked: needs both modes"
    big = next(r for r in table1.PAPER if r.key == ("P4", 16, 120))
    assert table1.time_verdict(big, informed) == "ok 4.000 <= 10.0 s (process)"
    late = table1.Measured("P4", 6, 60, "chronological", [table1.Run(**_run(600.0, 598.0, 900, 9000, "timeout"))])
    assert table1.ratio_verdict(row, informed, late) == "MISS >=19.8 < 20"
    late.runs[0].geometry["fail_conf"] = 12000
    assert table1.ratio_verdict(row, informed, late) == "ok >=25.8 >= 20"


def test_table1_options() -> None:
    args = table1.build_parser().parse_args(["--modes", "chronological", "--chronological-runs", "2"])
    assert args.modes == ["chronological"] and args.chronological_runs == 2 and args.runs == 5
    with pytest.raises(SystemExit):
        table1.build_parser().parse_args(["--modes", "informed,random"])
    with pytest.raises(SystemExit):
        table1.build_parser().parse_args(["--runs", "0"])


def test_both_hands_variant_of_a_shipped_problem() -> None:
    path = ROOT / "pddl" / "robot" / "p3_tray3.pddl"
    text, scene = both_hands.two_hand_variant(path.read_text(), path)
    assert scene is None
    assert text.splitlines()[0] == "; scene: p3_tray3.toml"
    assert "left right - hand" in text and "(empty left) (empty right)" in text
    assert text.count("- hand") == 1 and "right - hand" not in text.replace("left right - hand", "")


def test_both_hands_variant_keeps_the_scene_line(tmp_path: Path) -> None:
    (tmp_path / "mine.toml").write_text("")
    problem = tmp_path / "mine.pddl"
    problem.write_text("; scene: mine.toml\n(define (problem mine) (:domain robot)\n"
                       "  (:objects left - hand top - grasp tray - region can1 - movable)\n"
                       "  (:init (graspable can1) (clear can1)) ; left is busy?\n  (:goal (in can1 tray)))\n")
    text, scene = both_hands.two_hand_variant(problem.read_text(), problem)
    assert scene is None and text.splitlines()[0] == f"; scene: {(tmp_path / 'mine.toml').resolve()}"
    assert "(:objects left right - hand" in text and "(:init (empty right) (graspable can1)" in text
    shipped = "; scene: p2_tray2.toml\n" + problem.read_text().split("\n", 1)[1]
    assert both_hands.two_hand_variant(shipped, problem)[0].startswith("; scene: p2_tray2.toml\n")
    with pytest.raises(both_hands.VariantError):
        both_hands.two_hand_variant(text, problem)  # already two hands


def test_both_hands_table_and_options() -> None:
    def variant(hands: int, wall: float, planning: float) -> object:
        return both_hands.Variant(hands, "x.pddl", None, [both_hands.Run("solved", 0, wall, planning, 10, 4)])
    comparisons = [both_hands.Comparison("P2", variant(1, 2.0, 0.2), variant(2, 3.0, 1.0)),
                   both_hands.Comparison("P4", variant(1, 2.0, 0.2), variant(2, 5.0, 3.0))]
    out = both_hands.render(both_hands.table_lines(comparisons))
    assert "1.50        5.00  ok 1.50 <= 2" in out and "2.50       15.00  MISS 2.50 > 2" in out
    args = both_hands.build_parser().parse_args([])
    assert [name for name, _ in both_hands.problem_files(args)] == ["P2", "P3", "P4"]
    args = both_hands.build_parser().parse_args(["--problem-file", str(ROOT / "pddl" / "robot" / "p5_tray4.pddl")])
    assert [name for name, _ in both_hands.problem_files(args)] == ["p5_tray4"]
    assert args.runs == 3 and args.time_limit == 300 and args.backtracking == "informed"
    assert "unknown" in both_hands.problem_files(both_hands.build_parser().parse_args(["--problems", "P9"]))


rss2018 = _script("rss2018")


def test_rss2018_finds_the_instances_as_distributed(tmp_path: Path) -> None:
    for relative in ("problem1/hanoi_pb_3.pddl", "problem1/hanoi_xml/hanoi3.xml", "problem2/blocksworld_pb_C.pddl",
                     "problem2/blocksworld_xml/blocksworldC.xml", "problem2/blocksworld_pb_D.pddl",
                     "problem3/clutter_pb7.pddl", "problem3/clutter.xml"):
        (tmp_path / relative).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / relative).write_text("")
    found = {(i.name, i.family, i.target) for i in rss2018.instances(tmp_path)}
    # D has no scene here, so it is left out
    assert found == {("hanoi3", "hanoi", 10.0), ("C", "blocksworld", 60.0), ("clutter7", "clutter", 120.0)}


def test_rss2018_row_says_miss_for_a_timeout_and_ok_within_the_target() -> None:
    instance = rss2018.Instance("C", "blocksworld", Path("p.pddl"), Path("s.xml"))
    fast = rss2018.Outcome("C", ["solved"] * 3, [5.0, 4.0, 6.0], [2.0, 2.0, 2.0], 16, True, "collisions: none")
    assert "| 3/3 | 5.0 | 2.0 | 16 | yes |" in rss2018.row(instance, fast) and rss2018.row(instance, fast).endswith(
        "ok (<= 60 s) |")
    slow = rss2018.Outcome("C", ["timeout"], [121.0], [120.0])
    assert "| 0/1 | >121 |" in rss2018.row(instance, slow) and "MISS" in rss2018.row(instance, slow)


@pytest.mark.rss2018
def test_rss2018_runs_hanoi3_end_to_end(capsys) -> None:
    import helpers

    folder = helpers.rss2018_file("problem1/hanoi_pb_3.pddl").parent.parent
    assert rss2018.main(["--benchmarks", str(folder), "--only", "hanoi3", "--runs", "1"]) == 0
    line = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("| hanoi hanoi3"))
    assert "| 1/1 |" in line and "| yes |" in line and "collisions: none" in line and "goal: holds" in line
