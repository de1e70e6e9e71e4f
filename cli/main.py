"""The ``tamp`` command line.  Thin: parse options, call ``tamp`` and ``attachments``, print."""

from __future__ import annotations

import click

from cli.exit_codes import EXIT_CODES_HELP
from cli.attachments_command import attachments_command
from cli.compare_command import compare_command
from cli.solve_command import solve_command


class TampGroup(click.Group):
    """The command group; run from a real command line (arguments from ``sys.argv``), it lets
    the time-limit watchdog end the process (``cli.watchdog.allow_hard_exit``)."""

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


main.add_command(solve_command)
main.add_command(attachments_command)
main.add_command(compare_command)


if __name__ == "__main__":
    main()
