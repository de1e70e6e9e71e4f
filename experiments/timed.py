"""``python -m experiments.timed COMMAND ...``: run COMMAND and write its wall time to ``timing.json``.

Lab's own wall-clock figure for a command is taken after its monitoring thread, which
wakes once a second, has finished: it comes out rounded up to about a second, too coarse
for the sub-second runs of small problems.  This wrapper times the command from just
before it starts to its exit with ``time.perf_counter`` and exits with its exit code.  It
stays in the command's process group, so Lab's kill at the limit ends both (and then no
timing is written: the run was killed).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

TIMING_FILE = "timing.json"


def main(command: list[str]) -> int:
    if not command:
        print("usage: python -m experiments.timed COMMAND [ARG ...]", file=sys.stderr)
        return 2
    start = time.perf_counter()
    try:
        code = subprocess.call(command)
    except OSError as error:
        print(f"cannot run {command[0]}: {error.strerror}", file=sys.stderr)
        code = 127
    elapsed = time.perf_counter() - start
    # Written whole or not at all: Lab's kill at the limit may come at any moment.
    partial = Path(TIMING_FILE + ".partial")
    partial.write_text(json.dumps({"wall_time": round(elapsed, 4), "exit_code": code}) + "\n")
    partial.replace(TIMING_FILE)
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
