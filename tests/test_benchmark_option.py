"""The optional IPC benchmark set: found through --benchmarks / TAMP_BENCHMARKS, else skipped loudly.

These run pytest itself in a fresh process on one small parametrised test of
test_validation.py, whose first case uses a shipped example and whose second needs the set.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent
CASE = "test_validation.py::test_broken_plans_are_rejected_with_a_reason"


def pytest_run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    environment = {key: value for key, value in os.environ.items() if key != "TAMP_BENCHMARKS"}
    environment.update(env or {})
    return subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-rs", CASE, *args],
                          cwd=TESTS, env=environment, capture_output=True, text=True, timeout=300)


def test_without_the_set_its_tests_are_skipped_with_the_reason() -> None:
    run = pytest_run()
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 passed, 1 skipped" in run.stdout
    assert "needs the IPC classical benchmark set" in run.stdout
    assert "--benchmarks DIR or set TAMP_BENCHMARKS=DIR" in run.stdout
    assert "1 test(s) skipped: needs the IPC classical benchmark set" in run.stdout


def test_a_set_without_the_files_skips_naming_the_file(tmp_path: Path) -> None:
    run = pytest_run(env={"TAMP_BENCHMARKS": str(tmp_path)})
    assert run.returncode == 0, run.stdout + run.stderr
    assert "1 passed, 1 skipped" in run.stdout
    assert f"the benchmark set {tmp_path} has no {tmp_path / 'blocks' / 'domain.pddl'}" in run.stdout


def test_a_benchmarks_folder_that_does_not_exist_is_a_usage_error(tmp_path: Path) -> None:
    run = pytest_run("--benchmarks", str(tmp_path / "nowhere"))
    assert run.returncode == 4, run.stdout + run.stderr  # pytest's usage-error status
    assert f"--benchmarks {tmp_path / 'nowhere'}: no such folder" in run.stderr


def test_a_given_set_is_used(tmp_path: Path) -> None:
    """A stand-in set in the IPC layout (a shipped example under the IPC file name)."""
    examples = TESTS.parent / "pddl" / "classical" / "examples" / "blocks"
    (tmp_path / "blocks").mkdir()
    (tmp_path / "blocks" / "domain.pddl").write_text((examples / "domain.pddl").read_text())
    (tmp_path / "blocks" / "probBLOCKS-4-0.pddl").write_text((examples / "p02.pddl").read_text())
    for args, env in (((), {"TAMP_BENCHMARKS": str(tmp_path)}), (("--benchmarks", str(tmp_path)), {})):
        run = pytest_run(*args, env=env)
        assert run.returncode == 0, run.stdout + run.stderr
        assert "2 passed" in run.stdout and "skipped" not in run.stdout
