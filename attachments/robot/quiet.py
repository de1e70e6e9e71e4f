"""PyBullet's C-level chatter kept off the terminal, and URDF failures said plainly.

PyBullet prints from C, past Python's ``sys.stdout``/``sys.stderr``: a ``pybullet build
time: ...`` line on stderr when the module is first imported, and ``b3Error``/``b3Warning``
lines on stdout when ``loadURDF`` meets a file it dislikes (and then only raises
``pybullet.error: Cannot load URDF file.``).  A planner whose stdout is a plan or JSON cannot
have that, so the file descriptors 1 and 2 themselves are pointed at a temporary file
(``os.dup2``) around the import and around every ``loadURDF``; what was printed is kept, so
that a failed load can say why.

Use ``from attachments.robot.quiet import pybullet`` instead of ``import pybullet`` (the
first import is the one that prints), and ``load_urdf`` instead of ``pybullet.loadURDF``.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from attachments.robot.scene import SceneError


@dataclass
class Captured:
    """What C code wrote on stdout and stderr inside `c_output_captured` (set on exit)."""

    text: str = ""


@contextlib.contextmanager
def c_output_captured() -> Iterator[Captured]:
    """Send everything written on file descriptors 1 and 2 to a temporary file meanwhile."""
    captured = Captured()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    with tempfile.TemporaryFile() as sink:
        saved = os.dup(1), os.dup(2)
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield captured
        finally:
            for stream in (sys.stdout, sys.stderr):
                with contextlib.suppress(Exception):
                    stream.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", errors="replace")


with c_output_captured():
    import pybullet  # noqa: E402 - the import prints its build time from C


_B3_MESSAGE = re.compile(r"b3(Error|Warning)\[[^\]]*\]:\s*(.*?)(?=b3(?:Error|Warning)\[|\Z)", re.DOTALL)

def load_urdf(scene_path: str | Path, urdf_path: str | Path, **options: Any) -> int:
    """``pybullet.loadURDF(urdf_path, **options)`` without its C output; a file PyBullet cannot
    load is a SceneError naming the scene, the URDF and what PyBullet complained about."""
    failure: pybullet.error | None = None
    with c_output_captured() as captured:
        try:
            body = pybullet.loadURDF(str(urdf_path), **options)
        except pybullet.error as error:
            failure = error
    if failure is None:
        return body
    raise SceneError(f"{scene_path}: robot: PyBullet cannot load the URDF {urdf_path}: {_reason(captured.text, failure)}")


def _reason(printed: str, failure: Exception) -> str:
    """PyBullet's own error messages (its warnings if it gave no error), on one line."""
    found = [(kind, " ".join(text.split())) for kind, text in _B3_MESSAGE.findall(printed)]
    errors = [text for kind, text in found if kind == "Error" and text]
    messages = errors or [text for _, text in found if text]
    return "; ".join(dict.fromkeys(messages))[:500] if messages else str(failure)
