"""``tamp solve DOMAIN PROBLEM``: find a plan, print it and a statistics block."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import TextIO

import click

from cli import exit_codes, watchdog
from cli.errors import reported_errors
from cli.outputs import check_output_paths, write_plan_file
from tamp.backtracking import BACKTRACKERS, DEFAULT_BACKTRACKING
from tamp.heuristics import HEURISTICS
from tamp.planner import (DEFAULT_HEURISTIC, DEFAULT_SEARCH, HYBRID_SEARCH, PHASES, PlanResult, SolveMonitor,
                          json_text, solve)
from tamp.sexpr import InputError
from tamp.search import ENGINES


def _choices_help(table: dict) -> str:
    return "; ".join(f"{name}: {text}" for name, (_, text) in table.items())


class Seconds(click.ParamType):
    """A finite number of seconds >= 0 (click's FloatRange lets nan and inf through)."""

    name = "seconds"

    def convert(self, value, param, ctx):  # type: ignore[override]
        try:
            number = float(value)
        except (TypeError, ValueError):
            self.fail(f"'{value}' is not a number of seconds", param, ctx)
        if not math.isfinite(number) or number < 0:
            self.fail(f"expected a finite number of seconds >= 0, got '{value}'", param, ctx)
        return number


@click.command("solve", epilog=exit_codes.EXIT_CODES_HELP)
@click.argument("domain", type=click.Path(dir_okay=False, path_type=Path), required=False)
@click.argument("problem", type=click.Path(dir_okay=False, path_type=Path), required=False)
@click.option("--search", "search", default=None, type=click.Choice(list(ENGINES)),
              help=f"Search engine [default: {DEFAULT_SEARCH}; {HYBRID_SEARCH} for domains with attachments]. "
                   + _choices_help(ENGINES))
@click.option("--heuristic", default=DEFAULT_HEURISTIC, show_default=True,
              type=click.Choice(list(HEURISTICS)), help="Heuristic. " + _choices_help(HEURISTICS))
@click.option("--weight", default=2.0, show_default=True, type=click.FloatRange(min=1.0),
              help="Heuristic weight w of wastar.")
@click.option("--time-limit", type=Seconds(), default=None, metavar="SECONDS",
              help="Stop after this many seconds of wall-clock time, counted from the start of the process "
                   "(parse, ground, search, attachments, outputs): exit 4 with the statistics so far, at the "
                   f"latest {watchdog.MARGIN:g} s after the limit even if an attachment never returns.")
@click.option("--memory-limit", type=click.IntRange(min=1), default=None, metavar="MB",
              help="Cap the process's address space at MB megabytes (Linux RLIMIT_AS): beyond it the run ends "
                   "with 'out of memory' and exit 5.")
@click.option("--plan-file", type=click.Path(dir_okay=False, writable=True, path_type=Path),
              help="Write the plan here in IPC format: one (action arg ...) per line, then '; cost = N'.")
@click.option("--anytime", is_flag=True,
              help="After the first plan, look for cheaper ones until the time limit (weighted A* with weights "
                   "5, 3, 2, 1, pruning by the best cost, as LAMA does), or until the best is proven optimal. "
                   "With --plan-file FILE each better plan is written as it is found, to FILE.1, FILE.2, ... "
                   "(and the best to FILE at the end); its cost and time are reported.")
@click.option("--json", "as_json", is_flag=True,
              help="Print only a JSON object with status, plan and statistics on stdout.")
@click.option("--validate", is_flag=True,
              help="Check the plan with unified-planning's plan validator and report the verdict.")
@click.option("--quiet", "-q", is_flag=True, help="Print only the plan and the verdict, no statistics.")
@click.option("--attachments", "attachment_sources", multiple=True, metavar="FILE_OR_MODULE",
              help="Load attachment packages from a Python file or module (repeatable); installed "
                   "packages of the 'tamp.attachments' entry-point group are always available.")
@click.option("--resolution", "resolution_text", default="", metavar="PRED=N,...",
              help="Samples per action for each condition checker, e.g. can-move-pick=6,can-move-place=60 "
                   "(the seed paper's '6 x 60'); others keep their attachment's default.  'auto' (alone or "
                   "first, e.g. auto,can-move-place=120) deepens: one sample per checker first, doubled after "
                   "each search without a plan, up to those resolutions; memoised checks carry over.")
@click.option("--backtracking", "backtracking", default=None, type=click.Choice(list(BACKTRACKERS)),
              help=f"Geometric backtracking [default: {DEFAULT_BACKTRACKING}]. " + _choices_help(BACKTRACKERS))
@click.option("--no-geometric-backtracking", is_flag=True,
              help="Same as --backtracking off: give an action up as soon as its own samples fail (the seed "
                   "paper's ablation).")
@click.option("--scene", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Geometric scene file for the attachments (default: the problem's own, if any).")
@click.option("--render", "render_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Write pictures of the plan here (PNG key frames and an animated GIF), if the "
                   "attachments can draw.")
@click.option("--program", "program_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the plan as a robot program (a Python script that replays it), if the "
                   "attachments can.")
@click.option("--option", "package_options", multiple=True, metavar="NAME=VALUE",
              help="An option of the domain's attachment packages (repeatable), e.g. --option placement=border "
                   "for the robot package; 'tamp attachments' lists them.")
@click.option("--trace", is_flag=True, help="Record every checker attempt (step, cursor index, outcome) in --json.")
@click.option("--debug", is_flag=True, help="Show a traceback for errors.")
def solve_command(domain: Path, problem: Path, search: str | None, heuristic: str, weight: float,
                  time_limit: float | None, memory_limit: int | None, plan_file: Path | None, anytime: bool,
                  as_json: bool, validate: bool,
                  quiet: bool, attachment_sources: tuple[str, ...], resolution_text: str,
                  backtracking: str | None, no_geometric_backtracking: bool, scene: Path | None, render_dir: Path | None,
                  program_file: Path | None, package_options: tuple[str, ...], trace: bool, debug: bool) -> None:
    """Solve the PDDL problem PROBLEM of the domain DOMAIN.

    With no files, solves the built-in example (see the README).

    The default search is LAMA's first iteration: lazy greedy best-first search
    alternating the FF heuristic and the landmark count, with preferred operators,
    the configuration that solved the most IPC benchmarks measured (see the README).
    Domains with attachments default to the seed paper's depth-first search.  For optimal plans use `--search astar --heuristic hmax`.
    """
    monitor = SolveMonitor()
    guard = _start_watchdog(time_limit, monitor, as_json, quiet, plan_file)
    claim = guard.claim if guard is not None else None
    with reported_errors(debug, claim=claim, phase=lambda: PHASES.get(monitor.phase, monitor.phase)):
        if domain is None or problem is None:
            if domain is not None:
                raise InputError("give both DOMAIN and PROBLEM, or neither for the built-in example")
            from cli.builtin import builtin_example
            domain, problem, builtin_scene = builtin_example()
            scene = scene or builtin_scene
            if not as_json:
                click.echo(f"Built-in example: {domain} {problem}" + (f" --scene {scene}" if scene else ""))
        # Before any work: a plan found for an output that cannot be written would be lost.
        check_output_paths(plan_file, program_file, render_dir,
                           {"DOMAIN": domain, "PROBLEM": problem, "--scene": scene})
        if memory_limit is not None:
            from cli.memory import apply_memory_limit
            apply_memory_limit(memory_limit)
        progress = None if as_json or quiet else _progress_printer()
        resolutions, deepen_resolution = parse_resolutions(resolution_text)
        options = {name: str(value) for name, value in
                   (("scene", scene), ("render", render_dir), ("program", program_file)) if value is not None}
        options.update(parse_options(package_options))
        try:
            result = solve(domain, problem, search=search, heuristic=heuristic, time_limit=time_limit,
                           weight=weight, progress=progress, attachments=attachment_sources,
                           resolutions=resolutions, deepen_resolution=deepen_resolution,
                           backtracking=_backtracking(backtracking, no_geometric_backtracking), options=options,
                           trace=trace, monitor=monitor, started=guard.started if guard is not None else None,
                           anytime=anytime, on_plan=_anytime_reporter(plan_file, as_json or quiet) if anytime else None)
        except SystemExit as ended:  # our own code never calls sys.exit inside solve(): an attachment did
            raise InputError(f"sys.exit({ended.code!r}) was called while {PHASES.get(monitor.phase, monitor.phase)}"
                             f": an attachment package (or a module it imports) must not end the run") from None
        verdict = None
        if validate and result.status == "solved":
            from tamp.validation import validate_plan
            monitor.phase = "validation"
            verdict = validate_plan(domain, problem, result.plan, result.observed)
            result.statistics["valid"] = verdict.valid if verdict.checked else None
            result.statistics["validation"] = verdict.reason
        errors = list(result.statistics.get("output_errors", []))
        if plan_file is not None and result.status == "solved":
            monitor.phase = "plan-file"
            failure = write_plan_file(plan_file, result.ipc_text())
            if failure is not None:
                errors.append(failure)
                result.statistics.setdefault("output_errors", []).append(failure)
        monitor.phase = "printing"
        if claim is not None and not claim():
            watchdog.wait_for_the_end()  # the time limit passed: the watchdog prints and ends the run
        if as_json:
            click.echo(json_text(result.to_json()))
        else:
            _print_human(result, quiet, verdict)
        for message in errors:
            click.echo(f"error: {message}", err=True)
        code = exit_codes.BY_STATUS[result.status]
        if errors:
            code = exit_codes.INPUT_ERROR  # the plan is printed above, but a file it was asked for is missing
        if verdict is not None and verdict.checked and not verdict.valid:
            code = exit_codes.INTERNAL_ERROR  # a plan we print must be valid: this is a bug
    if guard is not None:
        guard.finished(code)
    sys.exit(code)


def _start_watchdog(time_limit: float | None, monitor: SolveMonitor, as_json: bool, quiet: bool,
                    plan_file: Path | None) -> "watchdog.Watchdog | None":
    """With --time-limit, on a real command line: end the run MARGIN s after the limit, whatever it does."""
    if time_limit is None or not watchdog.hard_exit_allowed():
        return None
    started = watchdog.process_start()
    guard = watchdog.Watchdog((started if started is not None else monitor.start) + time_limit + watchdog.MARGIN,
                              lambda out, err: _print_time_up(monitor, as_json, quiet, plan_file, out, err),
                              started)
    return guard.start()


def _print_time_up(monitor: SolveMonitor, as_json: bool, quiet: bool, plan_file: Path | None,
                   out: TextIO, err: TextIO) -> None:
    """What the watchdog prints when the run has not ended in time: what is known."""
    result = monitor.snapshot()
    phase = PHASES.get(monitor.phase, monitor.phase)
    solved = monitor.result is not None and monitor.result.status == "solved"
    if solved and plan_file is not None and monitor.phase in ("outputs", "done", "validation", "plan-file"):
        click.echo(f"error: --plan-file {plan_file}: not written (time limit reached while {phase}); "
                   f"the plan is printed on stdout", file=err)
    if as_json:
        click.echo(json_text(result.to_json()), file=out)
        return
    if solved:
        click.echo("Solution found.", file=out)
        for line in result.plan_lines():
            click.echo(line, file=out)
        click.echo(f"Time limit reached while {phase} (the plan above was found in time).", file=out)
    else:
        click.echo(f"Time limit reached before a plan was found (while {phase}).", file=out)
    if not quiet:
        click.echo(statistics_block(result.statistics, result.package_text), file=out)


def _backtracking(name: str | None, no_geometric_backtracking: bool) -> str | None:
    if no_geometric_backtracking:
        if name not in (None, "off"):
            raise InputError(f"--no-geometric-backtracking contradicts --backtracking {name}")
        return "off"
    return name


def parse_options(items: tuple[str, ...]) -> dict[str, str]:
    """``("placement=border",)`` -> {"placement": "border"}; the packages check the values."""
    options: dict[str, str] = {}
    for item in items:
        name, equals, value = item.partition("=")
        name = name.strip().lower()
        if not equals or not name or not value.strip():
            raise InputError(f"--option: expected NAME=VALUE, got '{item}'")
        if name in ("scene", "render", "program"):
            raise InputError(f"--option {name}: use --{name} for that")
        options[name] = value.strip()
    return options


MAX_RESOLUTION = 1_000_000  # samples per checker: beyond this no run ends in reasonable time


def parse_resolutions(text: str) -> tuple[dict[str, int], bool]:
    """``auto,can-move-pick=6,can-move-place=60`` -> ({"can-move-pick": 6, "can-move-place": 60}, True).

    ``auto`` asks for iterative resolution deepening up to the given (or default) resolutions.
    """
    resolutions: dict[str, int] = {}
    auto = False
    for item in filter(None, (part.strip() for part in text.split(","))):
        if item.lower() == "auto":
            auto = True
            continue
        name, _, value = item.partition("=")
        value = value.strip()
        if not value.isdigit() or int(value) < 1:
            raise InputError(f"--resolution: expected PREDICATE=N with N >= 1 (or 'auto'), got '{item}'")
        if len(value) > 7 or int(value) > MAX_RESOLUTION:
            raise InputError(f"--resolution: {name.strip()}={value} is more than {MAX_RESOLUTION} samples per "
                             f"action; use a smaller resolution (or 'auto' to let the planner deepen it)")
        resolutions[name.strip().lower()] = int(value)
    return resolutions, auto


def _progress_printer():
    def show(line: str) -> None:
        click.echo(line, err=True)
    return show


def _anytime_reporter(plan_file: Path | None, silent: bool):
    """What --anytime does with each better plan: FILE.N in IPC format, and a line on stderr."""
    started = time.perf_counter()

    def reached(result: PlanResult, number: int) -> None:
        written = ""
        if plan_file is not None:
            path = plan_file.with_name(f"{plan_file.name}.{number}")
            failure = write_plan_file(path, result.ipc_text())
            written = f", written to {path}" if failure is None else f" ({failure})"
        if not silent or plan_file is not None and written.startswith(" ("):
            click.echo(f"plan {number}: cost {result.cost:g}, {len(result.plan)} steps, after "
                       f"{time.perf_counter() - started:.2f} s{written}", err=True)

    return reached


def _print_human(result: PlanResult, quiet: bool, verdict) -> None:
    if result.status == "solved":
        click.echo("Solution found.")
        for line in result.plan_lines():
            click.echo(line)
    elif result.status == "unsolvable":
        click.echo("No plan exists: the reachable search space was exhausted.")
    else:
        phase = result.statistics.get("timeout_phase")
        click.echo("Time limit reached before a plan was found" + (f" (while {PHASES.get(phase, phase)})." if phase
                                                                   else "."))
    for line in result.statistics.get("outputs", []):
        click.echo(line)
    if verdict is not None and not verdict.checked:
        click.echo(f"Plan not validated: {verdict.reason}")
    elif verdict is not None:
        click.echo(f"Plan valid (unified-planning): {'yes' if verdict.valid else 'NO'}"
                   + ("" if verdict.valid else f" -- {verdict.reason}"))
    if quiet:
        return
    click.echo(statistics_block(result.statistics, result.package_text))


def _seconds(value: float | None) -> str:
    return "-" if value is None else f"{value:.4f}s"


def statistics_block(stats: dict, package_text: dict[str, list[str]] | None = None) -> str:
    """The end-of-run block, in the manner of Fast Downward's; '-' for a phase not reached (time limit).

    ``package_text``: the lines of each attachment package's own statistics (``PlanResult.package_text``),
    printed after the geometry under the package's name.
    """
    ground = _seconds(stats['ground_time'])
    if stats.get("facts") is not None:
        ground += f" ({stats['facts']} facts, {stats['operators']} operators)"
    lines = [
        f"Search: {stats['search'] or '-'} with {stats['heuristic']}"
        + (" and lmcount" if stats["search"] == "lama" and stats["heuristic"] != "lmcount" else ""),
        f"Parse time: {_seconds(stats['parse_time'])}",
        f"Ground time: {ground}",
        f"Search time: {_seconds(stats['search_time'])}",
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
    anytime = stats.get("anytime")
    if anytime:
        lines.append("Anytime plans (cost, steps, seconds into the search, weight): " + "; ".join(
            f"{plan['cost']:g}, {plan['length']}, {plan['time']:.2f} s, "
            + ("first search" if plan["weight"] is None else f"w={plan['weight']:g}") for plan in anytime["plans"])
            + (" -- the last is optimal" if anytime["optimal"] else ""))
    geometry = stats.get("geometry")
    if geometry:
        lines += [
            "Geometry (columns of the seed paper's Table 1):",
            f"  time {geometry['time']:.4f}s, time in attachments {geometry['attachment_time']:.4f}s",
            f"  #plans {geometry['plans']}, #sym bt {geometry['sym_bt']}, #acts {geometry['acts']}",
            f"  #conf {geometry['conf']}, #fail conf {geometry['fail_conf']}, #conf bt {geometry['conf_bt']}, "
            f"#fail c bt {geometry['fail_conf_bt']}",
            f"  resolution {geometry['resolution']}, geometric backtracking {geometry['backtracking']} "
            f"({geometry['geometric_backtracks']} episodes, {geometry['backjumps']} backjumps)",
            f"  memoised: {geometry['cache_hits']} cache hits, {geometry['nogood_hits']} explained failures; "
            f"deferred parts (IK, paths): {geometry['deferred_completed']} computed, {geometry['deferred_failed']} failed",
        ]
    for name, text in (package_text or {}).items():
        lines.append(f"{name}:")
        lines += [f"  {line}" for line in text]
    lines.append(f"Total time: {stats['total_time']:.4f}s")
    return "\n".join(lines)
