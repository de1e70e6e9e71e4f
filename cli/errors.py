"""One clear message and the input-error exit code for bad input; a traceback only with --debug."""

from __future__ import annotations

import contextlib
import sys
import traceback
from collections.abc import Iterator

import click

from cli import exit_codes
from tamp.sexpr import InputError


@contextlib.contextmanager
def reported_errors(debug: bool) -> Iterator[None]:
    try:
        yield
    except InputError as error:
        if debug:
            traceback.print_exc()
        click.echo(f"error: {error}", err=True)
        sys.exit(exit_codes.INPUT_ERROR)
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        sys.exit(130)
    except (SystemExit, click.exceptions.Exit):
        raise
    except Exception as error:  # a bug in the planner or an attachment: say so, do not hide it
        if debug:
            traceback.print_exc()
        else:
            click.echo(f"internal error: {type(error).__name__}: {error} (run with --debug for a traceback)",
                       err=True)
        sys.exit(exit_codes.INTERNAL_ERROR)
