"""``tamp solve DOMAIN PROBLEM``: find a plan, print it and a statistics block."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from cli import exit_codes
from cli.errors import reported_errors
from tamp.heuristics import HEURISTICS
from tamp.planner import DEFAULT_HEURISTIC, DEFAULT_SEARCH, PlanResult, solve
from tamp.search import ENGINES


def _choices_help(table: dict) -> str:
    return "; ".join(f"{name}: {text}" for name, (_, text) in table.items())


@click.command("solve", epilog=exit_codes.EXIT_CODES_HELP)
@click.argument("domain", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("problem", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--search", "search", default=DEFAULT_SEARCH, show_default=True,
              type=click.Choice(list(ENGINES)), help="Search engine. " + _choices_help(ENGINES))
@click.option("--heuristic", default=DEFAULT_HEURISTIC, show_default=True,
              type=click.Choice(list(HEURISTICS)), help="Heuristic. " + _choices_help(HEURISTICS))
@click.option("--weight", default=2.0, show_default=True, type=click.FloatRange(min=1.0),
              help="Heuristic weight w of wastar.")
@click.option("--time-limit", type=click.FloatRange(min=0.0), default=None, metavar="SECONDS",
              help="Stop after this many seconds of wall-clock time (parse + ground + search).")
@click.option("--plan-file", type=click.Path(dir_okay=False, writable=True, path_type=Path),
              help="Write the plan here in IPC format: one (action arg ...) per line, then '; cost = N'.")
@click.option("--json", "as_json", is_flag=True,
              help="Print only a JSON object with status, plan and statistics on stdout.")
@click.option("--validate", is_flag=True,
              help="Check the plan with unified-planning's plan validator and report the verdict.")
@click.option("--quiet", "-q", is_flag=True, help="Print only the plan and the verdict, no statistics.")
@click.option("--debug", is_flag=True, help="Show a traceback for errors.")
def solve_command(domain: Path, problem: Path, search: str, heuristic: str, weight: float,
                  time_limit: float | None, plan_file: Path | None, as_json: bool, validate: bool,
                  quiet: bool, debug: bool) -> None:
    """Solve the PDDL problem PROBLEM of the domain DOMAIN.

    The default search is lazy greedy best-first search with the FF heuristic and
    preferred operators, the fastest satisficing configuration measured on the IPC
    benchmarks (see the README).  For optimal plans use `--search astar --heuristic hmax`.
    """
    with reported_errors(debug):
        progress = None if as_json or quiet else _progress_printer()
        result = solve(domain, problem, search=search, heuristic=heuristic, time_limit=time_limit,
                       weight=weight, progress=progress)
        verdict = None
        if validate and result.status == "solved":
            from tamp.validation import validate_plan
            verdict = validate_plan(domain, problem, result.plan)
            result.statistics["valid"] = verdict.valid
            result.statistics["validation"] = verdict.reason
        if plan_file is not None and result.status == "solved":
            plan_file.write_text(result.ipc_text())
        if as_json:
            click.echo(json.dumps(result.to_json(), indent=2))
        else:
            _print_human(result, quiet, verdict)
        code = exit_codes.BY_STATUS[result.status]
        if verdict is not None and not verdict.valid:
            code = exit_codes.INTERNAL_ERROR
    sys.exit(code)


def _progress_printer():
    def show(line: str) -> None:
        click.echo(line, err=True)
    return show


def _print_human(result: PlanResult, quiet: bool, verdict) -> None:
    if result.status == "solved":
        click.echo("Solution found.")
        for line in result.plan_lines():
            click.echo(line)
    elif result.status == "unsolvable":
        click.echo("No plan exists: the reachable search space was exhausted.")
    else:
        click.echo("Time limit reached before a plan was found.")
    if verdict is not None:
        click.echo(f"Plan valid (unified-planning): {'yes' if verdict.valid else 'NO'}"
                   + ("" if verdict.valid else f" -- {verdict.reason}"))
    if quiet:
        return
    stats = result.statistics
    click.echo(statistics_block(stats))


def statistics_block(stats: dict) -> str:
    """The end-of-run block, in the manner of Fast Downward's."""
    lines = [
        f"Search: {stats['search']} with {stats['heuristic']}",
        f"Parse time: {stats['parse_time']:.4f}s",
        f"Ground time: {stats['ground_time']:.4f}s ({stats['facts']} facts, {stats['operators']} operators)",
        f"Search time: {stats['search_time']:.4f}s",
        f"Expanded {stats['expansions']} state(s).",
        f"Generated {stats['generations']} state(s).",
        f"Evaluated {stats['evaluations']} state(s).",
        f"Dead ends: {stats['dead_ends']} state(s).",
    ]
    if stats.get("reopenings"):
        lines.append(f"Reopened {stats['reopenings']} state(s).")
    if stats.get("backtracks"):
        lines.append(f"Symbolic backtracks: {stats['backtracks']}.")
    if stats.get("plan_length") is not None:
        lines.append(f"Plan length: {stats['plan_length']} step(s).")
        lines.append(f"Plan cost: {stats['plan_cost']}")
    lines.append(f"Total time: {stats['total_time']:.4f}s")
    return "\n".join(lines)
