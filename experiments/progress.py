"""A line on stderr as each run of a local experiment ends: ``[k/N] planner domain/problem status time``.

Lab's local runner only says which run it starts.  A thread watches the run directories
and parses each run whose planner has ended with the experiment's own parser, without
checking the plan (the parse step does that): a plan shows as found, with its length.
"""

from __future__ import annotations

import sys
import threading
from pathlib import Path
from typing import TextIO

from lab import tools

from experiments.parsers import FINISHED, SOLVED, make_parser

POLL_SECONDS = 0.5


def progress_line(done: int, total: int, props) -> str:
    width = len(str(total))
    parts = [f"[{done:>{width}}/{total}]", f"{props.get('algorithm', '?'):<9}",
             f"{props.get('domain')}/{props.get('problem')}", props.get("status", "?"),
             f"{float(props.get('wall_time', 0.0)):.2f} s"]
    if props.get("plan_length") is not None:
        parts.append(f"len {props['plan_length']}")
    if props.get("note") and props.get("status") != SOLVED:
        parts.append(f"({props['note']})")
    return " ".join(parts)


class RunWatcher:
    """Prints a progress line per finished run until ``stop()``; the rest when stopped."""

    def __init__(self, experiment_dir: Path, total: int, stream: TextIO = sys.stderr) -> None:
        self.experiment_dir = experiment_dir
        self.total = total
        self.stream = stream
        self._reported: set[Path] = set()
        self._parser = make_parser(validate=False)
        self._stopped = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)

    def __enter__(self) -> "RunWatcher":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stopped.set()
        self._thread.join()
        self._report_finished()

    def _watch(self) -> None:
        while not self._stopped.wait(POLL_SECONDS):
            self._report_finished()

    def _report_finished(self) -> None:
        for run_dir in sorted(self.experiment_dir.glob("runs-*-*/*")):
            if run_dir in self._reported or not _finished(run_dir):
                continue
            self._reported.add(run_dir)
            props = tools.Properties()
            try:
                self._parser.parse(run_dir, props)
            except (OSError, ValueError):  # a file being written: the final report parses it again
                continue
            print(progress_line(len(self._reported), self.total, props), file=self.stream, flush=True)


def _finished(run_dir: Path) -> bool:
    try:
        return FINISHED in (run_dir / "driver.log").read_text()
    except OSError:
        return False
