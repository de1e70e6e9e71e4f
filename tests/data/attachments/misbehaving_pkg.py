"""An attachment package that misbehaves on request, for tests/test_limits_and_outputs.py.

Domain and problems: ``tests/data/misbehaving/``.  ``--option mode=MODE`` picks where and
how it misbehaves (default ``ok``: a well-behaved package):

- ``exit``, ``sleep``, ``spin``, ``allocate``: the checker calls ``sys.exit(0)``, sleeps for
  1000 s, loops for ever, or allocates 1 MB blocks until it runs out of memory (it stops at
  ``ALLOCATION_CAP`` MB, so that without a memory limit the test fails instead of the machine);
- ``nan``, ``inf``: the checker's witness holds a NaN or an infinity;
- ``effect-exit``, ``finish-exit``, ``init-exit``, ``init-sleep``: ``sys.exit(0)`` in the
  effect applier, in the ``finish`` of a deferred witness, or in the initial-state builder
  (which may also sleep);
- ``entities-exit``: the checker fails at its first sample blaming the thing, and the state's
  ``entities()`` (read to remember that explanation) calls ``sys.exit(0)``;
- ``output-exit``, ``output-raise``, ``output-sleep``: the plan-output hook calls
  ``sys.exit(0)``, raises a RuntimeError, or sleeps for 1000 s;
- ``disk-full``: the plan-output hook fails as on a full disk (OSError ENOSPC) for the
  first file it is asked to write.

The plan-output hook writes ``--program FILE`` (one line per step) and ``--render DIR``
(``DIR/frames.txt``), creating missing folders, as the robot package does.
"""

from __future__ import annotations

import errno
import os
import sys
import time
from pathlib import Path

from tamp.attachment import AttachmentPackage, Deferred, Failure, ProblemContext, SolvedPlan

ALLOCATION_CAP = 1500  # MB

misbehaving = AttachmentPackage("misbehaving")
misbehaving.option("mode", "where and how to misbehave (see the module's docstring)")

_MODE = ["ok"]


@misbehaving.initial_state
def start(context: ProblemContext) -> tuple[str, ...]:
    mode = _MODE[0] = context.options.get("mode", "ok")
    if mode == "init-exit":
        sys.exit(0)
    if mode == "init-sleep":
        time.sleep(1000)
    return Quitter() if mode == "entities-exit" else ()


class Quitter(tuple):
    """A state whose entities() ends the process."""

    def entities(self) -> dict:
        sys.exit(0)


@misbehaving.checker("can-go", arity=1, resolution=2)
def can_go(state: tuple, args: tuple[str, ...], cursor) -> object:
    mode = _MODE[0]
    if mode == "exit":
        sys.exit(0)
    if mode == "sleep":
        time.sleep(1000)
    if mode == "spin":
        while True:
            pass
    if mode == "allocate":
        blocks = []
        for _ in range(ALLOCATION_CAP):
            blocks.append(bytes(1 << 20))
        return len(blocks)
    if mode == "nan":
        return {"x": float("nan"), "path": (1.0, float("-inf"))}
    if mode == "inf":
        return float("inf")
    if mode == "finish-exit":
        return Deferred(0, lambda geometry: sys.exit(0))
    if mode == "entities-exit" and cursor.index == 0:
        return Failure("in the way", {args[0]})
    return cursor.index


@misbehaving.effect("is-gone", arity=1)
def is_gone(state: tuple, args: tuple[str, ...], witness: object) -> tuple:
    if _MODE[0] == "effect-exit":
        sys.exit(0)
    return state + (args[0],)


@misbehaving.plan_output
def write_outputs(plan: SolvedPlan) -> list[str]:
    options = plan.context.options
    if _MODE[0] == "output-exit":
        sys.exit(0)
    if _MODE[0] == "output-raise":
        raise RuntimeError("the writer broke")
    if _MODE[0] == "output-sleep":
        time.sleep(1000)
    if _MODE[0] == "disk-full":
        target = Path(options.get("program") or Path(options.get("render", ".")) / "frames.txt")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(target))
    lines = []
    steps = "".join(f"({step.action} {' '.join(step.args)})\n" for step in plan.steps)
    if options.get("program"):
        target = Path(options["program"])
        target.parent.mkdir(parents=True, exist_ok=True)
        with open(target, "w", encoding="utf-8") as stream:
            stream.write(steps)
        lines.append(f"program: {target}")
    if options.get("render"):
        folder = Path(options["render"])
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "frames.txt").write_text(steps, encoding="utf-8")
        lines.append(f"pictures: {folder}/")
    return lines
