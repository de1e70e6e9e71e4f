"""Attachment packages' own statistics (``@package.statistics``): the core asks each package for
its figures at the end of a run and puts them in ``--json`` and the statistics block, knowing
nothing of what they mean.  The package here (``tests/data/attachments/counting_pkg.py``)
counts its checker's calls in its run's state.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tamp.planner import solve

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
DOMAIN = DATA / "counting" / "domain.pddl"
TWO = DATA / "counting" / "two.pddl"
PACKAGE = str(DATA / "attachments" / "counting_pkg.py")


def run(*args: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cli.main", "solve", DOMAIN, TWO, "--attachments", PACKAGE,
                           *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=60)


def test_the_figures_and_their_text_come_from_the_package() -> None:
    result = solve(DOMAIN, TWO, attachments=(PACKAGE,))
    assert result.status == "solved"
    figures = result.statistics["packages"]["counting"]
    assert figures == {"checker_calls": 4, "share": 0.5, "mode": "ok"}  # samples 0 and 1 for each thing
    assert result.package_text == {"counting": ["the checker was called 4 time(s)"]}


def test_two_runs_in_one_process_count_apart() -> None:
    first = solve(DOMAIN, TWO, attachments=(PACKAGE,)).statistics["packages"]
    assert solve(DOMAIN, TWO, attachments=(PACKAGE,)).statistics["packages"] == first


@pytest.mark.parametrize("mode, words", [
    ("raise", "the statistics hook of attachment package counting raised RuntimeError: the counter broke"),
    ("list", "the statistics hook of attachment package counting returned a list, not a dict of figures"),
    ("nested", "returned 'calls': {'all': 4}; figures are int, float or str"),
])
def test_a_broken_statistics_hook_gives_an_error_not_a_lost_plan(mode: str, words: str) -> None:
    result = solve(DOMAIN, TWO, attachments=(PACKAGE,), options={"stats": mode})
    assert result.status == "solved" and len(result.plan) == 2
    assert list(result.statistics["packages"]["counting"]) == ["error"]
    assert words in result.statistics["packages"]["counting"]["error"]
    assert result.package_text["counting"] == [f"error: {result.statistics['packages']['counting']['error']}"]


def test_a_failing_text_hook_leaves_the_plain_lines() -> None:
    result = solve(DOMAIN, TWO, attachments=(PACKAGE,), options={"stats": "text-raise"})
    assert result.package_text == {"counting": ["checker_calls: 4", "share: 0.5", "mode: text-raise"]}


def test_the_command_line_prints_them_in_the_block_and_in_json() -> None:
    done = run()
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[lines.index("counting:") + 1] == "  the checker was called 4 time(s)"
    assert lines.index("counting:") < len(lines) - 1 and lines[-1].startswith("Total time: ")
    quiet = run("--quiet")
    assert quiet.returncode == 0 and "counting:" not in quiet.stdout and "called" not in quiet.stdout
    answer = json.loads(run("--json").stdout)
    assert answer["statistics"]["packages"] == {"counting": {"checker_calls": 4, "share": 0.5, "mode": "ok"}}


def test_without_a_statistics_hook_there_is_no_packages_entry() -> None:
    trays = ROOT / "pddl" / "trays"
    assert "packages" not in solve(trays / "domain.pddl", trays / "tight-2.pddl").statistics
    blocks = ROOT / "pddl" / "classical" / "examples" / "blocks"
    assert "packages" not in solve(blocks / "domain.pddl", blocks / "p01.pddl").statistics
