"""Where ``tamp solve`` writes: checked before the search, so that a plan is not found for nothing.

``--plan-file FILE`` is written by the command line (its folder must exist); ``--program
FILE`` and ``--render DIR`` by the domain's attachment package, which creates missing
folders (so the nearest existing folder on the way must be writable).  A path that is a
folder where a file is wanted, lies under a regular file, in a folder that does not exist
or cannot be written, or names one of the input files, is an input error naming the option
and the path.  Writing can still fail later (a full disk): then the plan is printed on
stdout anyway and the run ends with the input-error exit code (``write_plan_file``).
"""

from __future__ import annotations

import os
from pathlib import Path

from tamp.sexpr import InputError


def check_output_paths(plan_file: Path | None, program_file: Path | None, render_dir: Path | None,
                       inputs: dict[str, Path | None]) -> None:
    """InputError naming the option and the path if an output cannot be written there.

    ``inputs`` are the files read (``{"DOMAIN": path, ...}``): no output may overwrite one.
    """
    outputs = {"--plan-file": plan_file, "--program": program_file, "--render": render_dir}
    if plan_file is not None:
        _check_file("--plan-file", plan_file, creates_folders=False, regular_only=False)
    if program_file is not None:
        # The robot package writes its program beside the file and renames it into place, which
        # would replace a device or a pipe: only a regular file (or a new one) will do.
        _check_file("--program", program_file, creates_folders=True, regular_only=True)
    if render_dir is not None:
        _check_folder("--render", render_dir)
    given = [(option, path) for option, path in outputs.items() if path is not None]
    for option, path in given:
        for name, source in inputs.items():
            if source is not None and _same(path, source):
                raise InputError(f"{option} {path}: that is the {name} file, which would be overwritten")
    for first, (option, path) in enumerate(given):
        for other, other_path in given[first + 1:]:
            if _same(path, other_path):
                raise InputError(f"{option} {path} and {other} {other_path}: the same place; give each its own")


def write_plan_file(path: Path, text: str) -> str | None:
    """Write the plan; None if it was written, else the message saying why not."""
    try:
        with open(path, "w", encoding="utf-8") as stream:
            stream.write(text)
    except OSError as error:
        _remove_partial(path)
        reason = error.strerror or str(error)
        return f"--plan-file {path}: the plan could not be written ({reason}); it is printed on stdout"
    return None


def _remove_partial(path: Path) -> None:
    """A plan file cut short by a full disk must not be read as the plan."""
    try:
        if path.is_file() and not path.is_symlink():
            path.unlink()
    except OSError:
        pass


def _check_file(option: str, path: Path, creates_folders: bool, regular_only: bool) -> None:
    try:
        if path.is_dir():
            raise InputError(f"{option} {path}: is a folder; give a file name")
        if path.exists():
            if regular_only and not path.is_file():
                raise InputError(f"{option} {path}: is not a regular file (a device or a pipe); give a file name")
            if not os.access(path, os.W_OK):
                raise InputError(f"{option} {path}: cannot be written (permission denied or a read-only file "
                                 f"system)")
            if regular_only:
                _check_writable_folder(option, path, path.parent)  # the new file is made beside it
            return
        if path.is_symlink():
            raise InputError(f"{option} {path}: is a link to a missing file")
        if creates_folders:
            _check_creatable(option, path)
            return
        parent = path.parent
        if not parent.exists():
            blocker = _nearest_existing(parent)
            if not blocker.is_dir():
                raise InputError(f"{option} {path}: {blocker} is a file, not a folder")
            raise InputError(f"{option} {path}: the folder {parent} does not exist")
        if not parent.is_dir():
            raise InputError(f"{option} {path}: {parent} is a file, not a folder")
        _check_writable_folder(option, path, parent)
    except OSError as error:
        raise InputError(f"{option} {path}: cannot be used ({error.strerror or error})") from None


def _check_folder(option: str, path: Path) -> None:
    try:
        if path.exists():
            if not path.is_dir():
                raise InputError(f"{option} {path}: is a file, not a folder")
            _check_writable_folder(option, path, path)
            return
        if path.is_symlink():
            raise InputError(f"{option} {path}: is a link to a missing folder")
        _check_creatable(option, path)
    except OSError as error:
        raise InputError(f"{option} {path}: cannot be used ({error.strerror or error})") from None


def _check_creatable(option: str, path: Path) -> None:
    """``path`` does not exist: its nearest existing ancestor must be a folder we can write in."""
    ancestor = _nearest_existing(path)
    if not ancestor.is_dir():
        raise InputError(f"{option} {path}: {ancestor} is a file, not a folder")
    _check_writable_folder(option, path, ancestor)


def _check_writable_folder(option: str, path: Path, folder: Path) -> None:
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: cannot write in the folder {folder} (permission denied or a "
                         f"read-only file system)")


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    for candidate in (path, *path.parents):
        if candidate.exists() or candidate.is_symlink():
            return candidate
    return Path("/")


def _same(first: Path, second: Path) -> bool:
    try:
        if first.exists() and second.exists():
            return os.path.samefile(first, second)
        return first.resolve() == second.resolve()
    except OSError:
        return False

