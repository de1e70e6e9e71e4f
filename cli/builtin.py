"""The built-in example that ``tamp solve`` runs when given no files."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

# (domain, problem, scene or None), relative to the installed pddl/ and scenes/ data.
BUILTIN_EXAMPLE = ("robot/domain.pddl", "robot/demo1.pddl", "demo1.toml")


def builtin_example() -> tuple[Path, Path, Path | None]:
    pddl = files("tamp_pddl")
    domain, problem, scene = BUILTIN_EXAMPLE
    scene_path = Path(str(files("tamp_scenes").joinpath(scene))) if scene else None
    return Path(str(pddl.joinpath(domain))), Path(str(pddl.joinpath(problem))), scene_path
