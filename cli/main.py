"""The ``tamp`` command line.  Thin: parse options, call ``tamp`` and ``attachments``, print."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from cli.arguments import HelpFormatter, UsageError
from cli.exit_codes import EXIT_CODES_HELP

# name -> (module, one line for `tamp --help`).  A command's module is imported only when that
# command runs: `tamp solve` must start fast, and the other commands import more.  Each module
# has add_arguments(parser) and run(arguments).
COMMANDS = {
    "solve": ("cli.solve_command", "Solve a PDDL problem (with no files: the built-in example)."),
    "attachments": ("cli.attachments_command", "List the registered attachments and their packages' options."),
    "compare": ("cli.compare_command", "Compare tamp with Fast Downward and pyperplan (a Downward Lab experiment)."),
}

DESCRIPTION = """\
A PDDL planner whose search can ask Python code about geometry.

Run `tamp COMMAND --help` for the options of each command."""


class _Version(argparse.Action):
    """--version, looked up only when asked (importlib.metadata is slow to import)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, **_: object) -> None:
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0,
                         help="Show the version and exit.")

    def __call__(self, parser, namespace, values, option_string=None):  # type: ignore[override]
        from importlib.metadata import version

        print(f"tamp, version {version('tamp-planner')}")
        parser.exit()


def build_parser(command: str | None, others: bool = True
                 ) -> tuple[argparse.ArgumentParser, argparse.ArgumentParser | None]:
    """The top-level parser, with the full options of ``command`` only (the others are listed,
    unless ``others`` is False: each parser costs start-up, see ``main``)."""
    parser = argparse.ArgumentParser(prog="tamp", description=DESCRIPTION, epilog=EXIT_CODES_HELP,
                                     formatter_class=HelpFormatter)
    parser.add_argument("--version", action=_Version)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    chosen = None
    for name, (module_name, summary) in COMMANDS.items():
        if name == command:
            chosen = commands.add_parser(name, help=summary, epilog=EXIT_CODES_HELP, formatter_class=HelpFormatter)
            importlib.import_module(module_name).add_arguments(chosen)
        elif others:  # never printed; our formatter has a fixed width, argparse's imports shutil (3 ms) to find one
            commands.add_parser(name, help=summary, formatter_class=HelpFormatter)
    return parser, chosen


def main(argv: Sequence[str] | None = None) -> None:
    """Run a command.  From a real command line (``argv`` None: the console script or ``python -m
    cli.main``), the time-limit watchdog may end the process (``cli.watchdog.allow_hard_exit``);
    a caller passing ``argv`` (a test) gets SystemExit instead."""
    if argv is None:
        from cli.watchdog import allow_hard_exit

        allow_hard_exit()
        argv = sys.argv[1:]
    argv = list(argv)
    # The top level takes no option with a value, so the first word not an option is the command.
    command = next((word for word in argv if not word.startswith("-")), None)
    # With the command first, the top level reads nothing else: it never prints its help or
    # the list of commands, so the others' parsers (a millisecond of start-up) are left out.
    known = command if command in COMMANDS else None
    parser, chosen = build_parser(known, others=known is None or argv[0] != known)
    if not argv:
        parser.print_help()
        sys.exit(2)
    arguments = parser.parse_args(argv)
    if arguments.command is None:
        parser.error("choose a command")
    assert chosen is not None
    try:
        importlib.import_module(COMMANDS[arguments.command][0]).run(arguments)
    except UsageError as error:
        chosen.error(str(error))
    sys.exit(0)


if __name__ == "__main__":
    main()
