"""A time limit that holds whatever the planner is doing.

The search reads the clock (``tamp.search.base.Deadline``), also around every attachment
call; but an attachment that sleeps or loops forever never returns to it, and parsing and
grounding do not look at the clock at all.  ``tamp solve --time-limit T`` therefore also
starts a ``Watchdog``: a daemon thread that wakes ``MARGIN`` seconds after the limit and, if
the run has not ended by then, prints what is known (the caller's ``on_time_up``: a "Time
limit reached" line and the statistics so far, or the JSON object with status "timeout"),
flushes stdout and stderr and ends the process with ``os._exit`` and the time-limit exit
code.  It needs the running Python code to let other threads run (sleeping, waiting on
I/O and ordinary Python loops do; a C extension that holds the interpreter lock for ever
does not).

The limit counts from the start of the process (``process_start``), so interpreter
start-up counts as well.  The watchdog only ends the process when ``tamp`` runs as a
program (``allow_hard_exit``, called by ``cli.main`` when it reads ``sys.argv``), never
inside a test runner that calls the command in its own process.
"""

from __future__ import annotations

import gc
import os
import sys
import threading
import time
from collections.abc import Callable
from typing import TextIO

from cli import exit_codes

MARGIN = 0.8  # seconds after the limit at which the watchdog ends the run
GRACE = 0.15  # a run that is printing its own result at that moment gets this long to finish
_LONGEST_WAIT = 3600.0  # Event.wait cannot take any float (OverflowError): wait in pieces

_hard_exit = False


def allow_hard_exit() -> None:
    """``tamp`` runs as a program: the watchdog may end the process."""
    global _hard_exit
    _hard_exit = True


def hard_exit_allowed() -> bool:
    return _hard_exit


def end_process(code: int, collect_garbage: bool) -> None:
    """``sys.exit(code)``; on a real command line (``allow_hard_exit``) and unless
    ``collect_garbage``, after ``gc.freeze()``.

    At exit the interpreter runs the cycle collector over every object still alive, which
    costs 5 to 10 ms of a small run's whole-process time (issue 10); frozen objects are left
    alone.  All that is lost is the finalizers of objects in reference cycles, which Python
    does not promise at exit anyway: exit handlers run, streams are flushed and the exit
    code is the same.  The caller asks for ``collect_garbage`` when code it does not own ran
    (an attachment package, unified-planning), whose finalizers might matter.
    """
    if _hard_exit and not collect_garbage:
        gc.freeze()
    sys.exit(code)


def process_start() -> float | None:
    """The ``time.perf_counter()`` reading at which this process started (Linux), or None."""
    try:
        with open("/proc/self/stat", encoding="ascii") as stat:
            text = stat.read()
        started_ticks = int(text[text.rindex(")") + 2:].split()[19])  # field 22, starttime
        age = time.clock_gettime(time.CLOCK_BOOTTIME) - started_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return None
    if not 0.0 <= age < 60.0:  # not a fresh command-line process: count from now
        return None
    return time.perf_counter() - age


class Watchdog:
    """Ends the process at ``deadline`` (a ``time.perf_counter()`` value) unless the run ended.

    The main thread calls ``claim()`` before it prints its own result (or an error): from
    then on the watchdog prints nothing.  ``claim()`` returns False when the watchdog has
    already started printing; the caller must then print nothing and wait for the end.
    ``finished(code)`` says that the result is out, with the exit code it ends with.
    ``on_time_up(stdout, stderr)`` prints what is known, on the streams the run started with.
    """

    def __init__(self, deadline: float, on_time_up: Callable[[TextIO, TextIO], None],
                 started: float | None = None) -> None:
        self.deadline = deadline
        self.started = started  # where the limit is counted from (the process's start), if known
        self.on_time_up = on_time_up
        # The streams of the start: the run may have redirected sys.stdout for a while (the
        # grounder silences Fast Downward's translator) when the watchdog has to print.
        self.stdout, self.stderr = sys.stdout, sys.stderr
        self._lock = threading.Lock()
        self._claimed = False
        self._fired = False
        self._done = threading.Event()
        self._code = exit_codes.TIME_LIMIT
        self._thread = threading.Thread(target=self._run, name="tamp-time-limit", daemon=True)

    def start(self) -> "Watchdog":
        self._thread.start()
        return self

    def claim(self) -> bool:
        with self._lock:
            if self._fired:
                return False
            self._claimed = True
            return True

    def finished(self, code: int) -> None:
        self._code = code
        self._done.set()

    def _run(self) -> None:
        while True:
            remaining = self.deadline - time.perf_counter()
            if remaining <= 0:
                break
            time.sleep(min(remaining, _LONGEST_WAIT))
        with self._lock:
            claimed = self._claimed
            self._fired = not claimed
        if claimed:
            # The run is printing its own result, or exiting: let it, briefly.
            code = self._code if self._done.wait(GRACE) else exit_codes.TIME_LIMIT
            self._flush()
            os._exit(code)
        # Printing may block (a pipe nobody reads): the run ends GRACE later all the same.
        threading.Thread(target=_exit_after, args=(GRACE,), name="tamp-time-limit-last", daemon=True).start()
        try:
            self.on_time_up(self.stdout, self.stderr)
        except BaseException as error:  # noqa: BLE001 -- whatever happens, the run ends now
            try:
                print(f"Time limit reached ({type(error).__name__} while reporting: {error})", file=self.stdout,
                      flush=True)
            except BaseException:  # noqa: BLE001
                pass
        self._flush()
        os._exit(exit_codes.TIME_LIMIT)

    def _flush(self) -> None:
        for stream in (self.stdout, self.stderr, sys.stdout, sys.stderr):
            try:
                stream.flush()
            except BaseException:  # noqa: BLE001 -- a closed or full stream must not keep the run alive
                pass


def wait_for_the_end() -> None:
    """The watchdog is printing the result and will end the process: wait for it."""
    while True:
        time.sleep(_LONGEST_WAIT)


def _exit_after(seconds: float) -> None:
    time.sleep(seconds)
    os._exit(exit_codes.TIME_LIMIT)
