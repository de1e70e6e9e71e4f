"""The ``tamp`` command line itself: help, version, usage errors (argparse), in fresh processes."""

from __future__ import annotations

import subprocess
import sys

from helpers import REPO


def tamp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cli.main", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=120)


def test_help_lists_every_command_and_the_exit_codes() -> None:
    done = tamp("--help")
    assert done.returncode == 0, done.stderr
    for command in ("solve", "attachments", "compare"):
        assert f"\n    {command}" in done.stdout, done.stdout
    assert "Exit codes: 0 plan found" in done.stdout


def test_no_command_prints_the_help_and_is_a_usage_error() -> None:
    done = tamp()
    assert done.returncode == 2
    assert done.stdout.startswith("usage: tamp"), done.stdout


def test_an_unknown_command_is_a_usage_error_that_names_the_commands() -> None:
    done = tamp("slove", "a.pddl", "b.pddl")
    assert done.returncode == 2
    assert "invalid choice: 'slove'" in done.stderr and "'solve'" in done.stderr, done.stderr


def test_version() -> None:
    done = tamp("--version")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("tamp, version "), done.stdout


def test_solve_help_names_the_default_search_and_every_choice() -> None:
    from tamp.heuristics import HEURISTICS
    from tamp.search import ENGINES

    done = tamp("solve", "--help")
    assert done.returncode == 0, done.stderr
    text = " ".join(done.stdout.split())
    assert "LAMA's first iteration" in text and "[default: lama; dfs for domains with attachments]" in text, text
    for name in (*ENGINES, *HEURISTICS):
        assert f"{name}:" in text, name
    assert "Exit codes:" in text


def test_a_bad_choice_is_a_usage_error_naming_the_option_and_the_choices() -> None:
    done = tamp("solve", "d.pddl", "p.pddl", "--heuristic", "hfff")
    assert done.returncode == 2 and done.stdout == ""
    assert "argument --heuristic: invalid choice: 'hfff' (choose from " in done.stderr, done.stderr


def test_compare_help_and_a_missing_folder() -> None:
    done = tamp("compare", "--help")
    assert done.returncode == 0, done.stderr
    assert "Downward Lab experiment" in done.stdout and "--slurm" in done.stdout
    missing = tamp("compare", str(REPO / "no-such-folder"))
    assert missing.returncode == 2
    assert "argument BENCH_DIR:" in missing.stderr and "does not exist" in missing.stderr, missing.stderr
