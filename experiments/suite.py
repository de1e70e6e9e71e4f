"""A benchmark set laid out as the IPC distributes it: ``<domain>/domain.pddl`` and problems beside it."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from experiments import SetupError


@dataclass(frozen=True)
class BenchmarkTask:
    domain: str
    problem: str  # file stem, e.g. "p03"
    domain_file: Path
    problem_file: Path

    @property
    def label(self) -> str:
        return f"{self.domain}/{self.problem}"


def natural_key(text: str) -> list:
    """p2 before p10."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def find_tasks(bench_dir: Path, domains: Sequence[str] | None = None,
               max_problems: int | None = None) -> list[BenchmarkTask]:
    """Every ``<domain>/domain.pddl`` with the other ``.pddl`` files of its folder as problems.

    The paths are absolute (resolved against the current directory now): every run starts
    in a run directory of its own, where a relative path would name nothing.
    """
    bench_dir = Path(bench_dir).absolute()
    if not bench_dir.is_dir():
        raise SetupError(f"{bench_dir} is not a folder")
    folders = sorted((path for path in bench_dir.iterdir() if (path / "domain.pddl").is_file()),
                     key=lambda path: natural_key(path.name))
    if domains:
        known = {folder.name for folder in folders}
        missing = [name for name in domains if name not in known]
        if missing:
            raise SetupError(f"no domain folder {', '.join(missing)} in {bench_dir} "
                             f"(there are: {', '.join(sorted(known))})")
        folders = [folder for folder in folders if folder.name in domains]
    tasks = []
    for folder in folders:
        problems = sorted((path for path in folder.glob("*.pddl") if path.name != "domain.pddl"),
                          key=lambda path: natural_key(path.name))
        if max_problems is not None:
            problems = problems[:max_problems]
        tasks.extend(BenchmarkTask(folder.name, problem.stem, folder / "domain.pddl", problem)
                     for problem in problems)
    return tasks
