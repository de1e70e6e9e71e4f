"""``tamp compare BENCH_DIR``: tamp vs Fast Downward lama-first vs pyperplan; the logic is in ``tamp.comparison``.

``tamp.comparison`` is imported only when the command runs: every ``tamp`` invocation
imports this module, and ``tamp solve`` must start fast.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import click

DEFAULT_PLANNERS = "tamp,fd,pyperplan"
RUN_ERROR_EXIT = 1  # some run ended in an error; click's usage errors exit 2


def _names(value: str | None) -> list[str] | None:
    if value is None:
        return None
    return [name.strip() for name in value.split(",") if name.strip()]


@click.command("compare")
@click.argument("bench_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--time-limit", type=click.FloatRange(min=0.1), default=60.0, show_default=True, metavar="SECONDS",
              help="Wall-clock limit of every run, the same for all planners (the process group is killed).")
@click.option("--planners", default=DEFAULT_PLANNERS, show_default=True,
              help="Comma-separated planners to run: tamp, fd (Fast Downward lama-first), pyperplan (GBFS, hFF).")
@click.option("--domains", default=None, help="Comma-separated domain folders of BENCH_DIR (default: all).")
@click.option("--max-problems", type=click.IntRange(min=1), default=None, metavar="N",
              help="Only the first N problems of each domain (natural file-name order).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None, metavar="DIR",
              help="Write DIR/results.csv (a row per run, as it ends) and DIR/results.json.")
@click.option("--repeat", type=click.IntRange(min=1), default=1, show_default=True, metavar="K",
              help="Run each planner K times per problem and report the median time.")
@click.option("--tamp-option", "tamp_options", multiple=True, metavar="OPTION",
              help='Pass OPTION to `tamp solve`; repeatable, split like a shell: --tamp-option="--search gbfs".')
def compare_command(bench_dir: Path, time_limit: float, planners: str, domains: str | None,
                    max_problems: int | None, out_dir: Path | None, repeat: int,
                    tamp_options: tuple[str, ...]) -> None:
    """Run tamp, Fast Downward and pyperplan on every BENCH_DIR/<domain>/domain.pddl and its problems.

    Each run is a separate process, timed from launch to exit; each plan is checked with
    unified-planning's validator and counts only if valid.  Progress goes to stderr, the
    table per domain and the summary to stdout.

    Exit status: 0 when every run ended with a plan, a proof that none exists or at the time
    limit; 1 when some run ended in an error (it could not read its input, crashed, ...);
    2 for bad options.
    """
    from tamp.comparison import PLANNERS, ComparisonConfig, error_records, run_comparison

    chosen = _names(planners) or []
    unknown = [name for name in chosen if name not in PLANNERS]
    if unknown or not chosen:
        raise click.BadParameter(f"choose from {', '.join(PLANNERS)}", param_hint="--planners")
    passthrough = [word for option in tamp_options for word in shlex.split(option)]
    # Every run starts in a temporary directory of its own: relative paths must be resolved here.
    bench_dir = bench_dir.absolute()
    config = ComparisonConfig(bench_dir=bench_dir, time_limit=time_limit, planners=chosen,
                              domains=_names(domains), max_problems=max_problems, repeat=repeat,
                              tamp_options=passthrough, out_dir=out_dir)
    try:
        result = run_comparison(config, progress=lambda line: click.echo(line, err=True))
    except ValueError as error:
        raise click.UsageError(str(error)) from None
    click.echo(result.report())
    if out_dir is not None:
        click.echo(f"\nResults: {out_dir / 'results.csv'} and {out_dir / 'results.json'}")
    errors = error_records(result)
    if errors:
        first = errors[0]
        click.echo(f"error: {len(errors)} of {len(result.records)} runs ended in an error, so the comparison is "
                   f"incomplete; the first: {first.planner} on {first.domain}/{first.problem}: "
                   f"{first.note or 'exit code ' + str(first.exit_code)}", err=True)
        sys.exit(RUN_ERROR_EXIT)
