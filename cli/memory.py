"""``tamp solve --memory-limit MB``: a cap on the process's address space (Linux RLIMIT_AS).

With the cap, an allocation beyond it fails inside Python as a ``MemoryError``, which the
command line reports as "out of memory (limit N MB)" with its own exit code
(``cli.exit_codes.OUT_OF_MEMORY``) instead of being killed by the system.  The cap counts
virtual memory: the interpreter and its libraries already take some before the problem
is read, so a cap below that is refused.
"""

from __future__ import annotations

from tamp.sexpr import InputError

MB = 1 << 20
RESERVE_BYTES = 4 * MB  # set aside at the start, freed to report an out-of-memory error

_reserve: bytearray | None = None
_limit_mb: int | None = None


def address_space_mb() -> int | None:
    """The process's current virtual memory (VmSize) in MB, or None if unknown."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) // 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def apply_memory_limit(megabytes: int) -> None:
    """Cap the address space at ``megabytes`` MB; an InputError if that is not possible."""
    global _reserve, _limit_mb
    try:
        import resource
    except ImportError:
        raise InputError("--memory-limit: not supported on this platform (it needs the 'resource' module, "
                         "as on Linux)") from None
    limit = megabytes * MB
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY and limit > hard:
        raise InputError(f"--memory-limit {megabytes}: more than this process may use ({hard // MB} MB, the "
                         f"hard limit of its address space)")
    if limit >= 1 << 62:
        raise InputError(f"--memory-limit {megabytes}: too large")
    used = address_space_mb()
    if used is not None and megabytes <= used + RESERVE_BYTES // MB:
        raise InputError(f"--memory-limit {megabytes}: the planner already uses {used} MB of address space "
                         f"before it reads the problem; give more than {used + RESERVE_BYTES // MB} MB")
    _reserve = bytearray(RESERVE_BYTES)
    try:
        resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    except (ValueError, OSError) as error:
        _reserve = None
        raise InputError(f"--memory-limit {megabytes}: cannot be set ({error})") from None
    _limit_mb = megabytes


def limit_mb() -> int | None:
    """The --memory-limit in force, if any."""
    return _limit_mb


def release_reserve() -> None:
    """Free the memory set aside, so that the out-of-memory message can be printed."""
    global _reserve
    _reserve = None
