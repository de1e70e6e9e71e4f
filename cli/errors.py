"""One clear message and the input-error exit code for bad input; a traceback only with --debug.

Running out of memory (a ``MemoryError``, e.g. under ``--memory-limit``) is no bug and no
bad input: it gets its own message and exit code (``exit_codes.OUT_OF_MEMORY``), also when
code that reports errors as bad input wrapped it (an attachment module that ran out of
memory while it was imported).
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator

from cli import exit_codes, memory
from cli.watchdog import wait_for_the_end
from tamp.sexpr import InputError


@contextlib.contextmanager
def reported_errors(debug: bool, claim: Callable[[], bool] | None = None,
                    phase: Callable[[], str] | None = None) -> Iterator[None]:
    """Report what the body raises as one message and the matching exit code.

    ``claim`` (``Watchdog.claim``) is asked before anything is printed: False means the
    time-limit watchdog is printing the result, so nothing more is printed here.  ``phase``
    says what the run was doing, for the out-of-memory message.
    """
    try:
        yield
    except MemoryError as error:
        _out_of_memory(error, debug, claim, phase)
    except InputError as error:
        if _caused_by_memory(error):
            _out_of_memory(error, debug, claim, phase)
        _claim(claim)
        if debug:
            _print_traceback()
        print(f"error: {error}", file=sys.stderr)
        sys.exit(exit_codes.INPUT_ERROR)
    except KeyboardInterrupt:
        _claim(claim)
        print("interrupted", file=sys.stderr)
        sys.exit(130)
    except SystemExit:
        raise
    except Exception as error:  # a bug in the planner or an attachment: say so, do not hide it
        _claim(claim)
        if debug:
            _print_traceback()
        else:
            print(f"internal error: {type(error).__name__}: {error} (run with --debug for a traceback)",
                  file=sys.stderr)
        sys.exit(exit_codes.INTERNAL_ERROR)


def out_of_memory_message(phase: str | None = None) -> str:
    limit = memory.limit_mb()
    where = f" while {phase}" if phase else ""
    if limit is not None:
        return f"out of memory (limit {limit} MB, --memory-limit){where}"
    return f"out of memory{where} (no --memory-limit was set: the system's memory ran out)"


def _out_of_memory(error: BaseException, debug: bool, claim, phase) -> None:
    memory.release_reserve()
    if error.__traceback__ is not None:
        import traceback  # after the reserve is released: a classical run never imports it

        if debug:
            try:
                traceback.print_exception(error)
            except MemoryError:
                pass
        traceback.clear_frames(error.__traceback__)  # let the frames' data go before printing
    _claim(claim)
    try:
        where = phase() if phase is not None else None
    except Exception:  # noqa: BLE001 -- the message matters more than the phase
        where = None
    print(f"error: {out_of_memory_message(where)}", file=sys.stderr)
    sys.exit(exit_codes.OUT_OF_MEMORY)


def _print_traceback() -> None:
    import traceback  # only for --debug: start-up matters more

    traceback.print_exc()


def _caused_by_memory(error: BaseException) -> bool:
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, MemoryError):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


def _claim(claim: Callable[[], bool] | None) -> None:
    if claim is not None and not claim():
        wait_for_the_end()
