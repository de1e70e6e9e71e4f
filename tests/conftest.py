"""Test-suite options: where the optional IPC benchmark set is.

The default tests use only what the project ships (``pddl/``, ``scenes/``) or problems they
write themselves, so they pass on a fresh clone with nothing beside it.  Tests that need
the IPC classical benchmark set (``<domain>/domain.pddl`` and its problems, e.g. the
Fast Downward benchmark collection's blocks, depot, gripper, logistics00, miconic,
rovers, satellite and visitall-sat11) find it through

    python -m pytest --benchmarks DIR        or        TAMP_BENCHMARKS=DIR python -m pytest

and are skipped, with a reason saying so, when neither is given (``-rs`` lists them; the
summary counts them).  A test asks for the set with the ``benchmarks`` marker or
``helpers.benchmark(domain, problem)``; any other failure is a failure.

The RA-L 2018 TAMP benchmark scenes (hanoi, blocksworld, clutter: XML and OBJ files) are
found the same way, through ``--rss2018 DIR`` or ``TAMP_RSS2018=DIR``; tests that need them
carry the ``rss2018`` marker or call ``helpers.rss2018_file(relative)``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import helpers

# Node ids of the tests skipped for want of the benchmark set or scenes, for the closing summary lines.
_SKIPPED: dict[str, set[str]] = {helpers.MISSING_BENCHMARKS: set(), helpers.MISSING_RSS2018: set()}


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--benchmarks", metavar="DIR", default=None,
                     help=f"folder of the IPC classical benchmark set (<domain>/domain.pddl and problems); "
                          f"default: the environment variable {helpers.BENCHMARKS_VARIABLE}; without either, "
                          f"the tests that need it are skipped")
    parser.addoption("--rss2018", metavar="DIR", default=None,
                     help=f"folder of the RA-L 2018 TAMP benchmark scenes (problem1/hanoi_xml/..., problem2/..., "
                          f"problem3/...); default: the environment variable {helpers.RSS2018_VARIABLE}; without "
                          f"either, the tests that need them are skipped")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "benchmarks: needs the IPC benchmark set (--benchmarks DIR or "
                                       f"{helpers.BENCHMARKS_VARIABLE}); skipped without it")
    given = config.getoption("--benchmarks")
    source = "--benchmarks"
    if not given:
        given, source = os.environ.get(helpers.BENCHMARKS_VARIABLE) or None, helpers.BENCHMARKS_VARIABLE
    if given:
        folder = Path(given).expanduser().resolve()
        if not folder.is_dir():
            raise pytest.UsageError(f"{source} {given}: no such folder (it should hold <domain>/domain.pddl "
                                    f"and the problems)")
        helpers.use_benchmarks(folder)
    config.addinivalue_line("markers", "rss2018: needs the RA-L 2018 TAMP benchmark scenes (--rss2018 DIR or "
                                       f"{helpers.RSS2018_VARIABLE}); skipped without them")
    given = config.getoption("--rss2018") or os.environ.get(helpers.RSS2018_VARIABLE) or None
    if given:
        folder = Path(given).expanduser().resolve()
        if not folder.is_dir():
            source = "--rss2018" if config.getoption("--rss2018") else helpers.RSS2018_VARIABLE
            raise pytest.UsageError(f"{source} {given}: no such folder (it should hold problem1/, problem2/ and "
                                    f"problem3/ of the RA-L 2018 benchmarks)")
        helpers.use_rss2018(folder)


def pytest_runtest_setup(item: pytest.Item) -> None:
    if item.get_closest_marker("rss2018") is not None and helpers.RSS2018 is None:
        pytest.skip(helpers.MISSING_RSS2018)
    if item.get_closest_marker("benchmarks") is None:
        return
    if not helpers.benchmarks_given():
        pytest.skip(helpers.MISSING_BENCHMARKS)
    callspec = getattr(item, "callspec", None)
    wanted = [value for value in (callspec.params.values() if callspec else ())
              if isinstance(value, Path) and value.is_relative_to(helpers.BENCHMARKS)]
    missing = [str(path) for path in wanted if not path.exists()]
    if missing:
        pytest.skip(f"the benchmark set {helpers.BENCHMARKS} has no {', '.join(missing)}")


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.skipped and isinstance(report.longrepr, tuple):
        for reason, skipped in _SKIPPED.items():
            if reason in str(report.longrepr[2]):
                skipped.add(report.nodeid)


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    for reason, skipped in _SKIPPED.items():
        if skipped:
            terminalreporter.write_line(f"{len(skipped)} test(s) skipped: {reason}", yellow=True)
