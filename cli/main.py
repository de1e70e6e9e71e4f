"""The ``tamp`` command line.  Thin: parse options, call ``tamp`` and ``attachments``, print."""

from __future__ import annotations

import importlib

import click

from cli.exit_codes import EXIT_CODES_HELP

# Each command's module is imported when that command runs (or --help lists them all):
# `tamp solve` must start fast, and the other commands import more.
COMMANDS = {"solve": ("cli.solve_command", "solve_command"),
            "attachments": ("cli.attachments_command", "attachments_command"),
            "compare": ("cli.compare_command", "compare_command")}


class TampGroup(click.Group):
    """The command group; run from a real command line (arguments from ``sys.argv``), it lets
    the time-limit watchdog end the process (``cli.watchdog.allow_hard_exit``).  Its commands
    are loaded lazily (``COMMANDS``)."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in COMMANDS:
            return None
        module, attribute = COMMANDS[name]
        return getattr(importlib.import_module(module), attribute)

    def main(self, args=None, *rest, **options):  # type: ignore[override]
        if args is None:  # the console script or ``python -m cli.main``, not a test runner's invoke
            from cli.watchdog import allow_hard_exit
            allow_hard_exit()
        return super().main(args, *rest, **options)


@click.group(cls=TampGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
             epilog=EXIT_CODES_HELP)
@click.version_option(package_name="tamp-planner")
def main() -> None:
    """A PDDL planner whose search can ask Python code about geometry.

    Run `tamp COMMAND --help` for the options of each command.
    """


if __name__ == "__main__":
    main()
