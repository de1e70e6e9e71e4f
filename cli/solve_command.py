"""``tamp solve DOMAIN PROBLEM``: find a plan, print it and a statistics block."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TextIO

from cli import exit_codes, watchdog
from cli.arguments import choices_help, integer_at_least, number_at_least, options_of, seconds
from cli.errors import reported_errors
from cli.outputs import check_output_paths, write_plan_file
from tamp.backtracking import BACKTRACKERS, DEFAULT_BACKTRACKING
from tamp.heuristics import HEURISTICS
from tamp.planner import (DEFAULT_HEURISTIC, DEFAULT_SEARCH, HYBRID_HEURISTIC, HYBRID_SEARCH, PHASES, PlanResult,
                          SolveMonitor, json_text, solve)
from tamp.sexpr import InputError
from tamp.search import ENGINES, LAMA_ENGINES


DESCRIPTION = """\
Solve the PDDL problem PROBLEM of the domain DOMAIN.

With no files, solves the built-in example (see the README).

The default search is LAMA's first iteration: lazy greedy best-first search alternating
the FF heuristic and the landmark count, with preferred operators, the configuration that
solved the most IPC benchmarks measured (see the README).  Domains with attachments default
to the seed paper's depth-first search with the landmark count, and a goal of alternatives
(or ...) is then searched one alternative at a time, in turns of doubling effort.  For
optimal plans use `--search astar --heuristic hmax`."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The paths are only paths here: what is wrong with one (a folder given for a file, ...) is
    reported by ``check_output_paths`` and the reader, in one line that names the option."""
    parser.description = DESCRIPTION
    parser.add_argument("domain", type=Path, nargs="?", metavar="DOMAIN", help="The PDDL domain file.")
    parser.add_argument("problem", type=Path, nargs="?", metavar="PROBLEM", help="The PDDL problem file.")
    parser.add_argument("--search", default=None, choices=list(ENGINES), metavar="ENGINE",
                        help=f"Search engine [default: {DEFAULT_SEARCH}; {HYBRID_SEARCH} for domains with "
                             "attachments]. " + choices_help(ENGINES))
    parser.add_argument("--heuristic", default=None, choices=list(HEURISTICS), metavar="NAME",
                        help=f"Heuristic [default: {DEFAULT_HEURISTIC}; {HYBRID_HEURISTIC} for domains with "
                             "attachments]. " + choices_help(HEURISTICS))
    parser.add_argument("--weight", default=2.0, type=number_at_least(1.0), metavar="W",
                        help="Heuristic weight w of wastar [default: 2].")
    parser.add_argument("--time-limit", type=seconds, default=None, metavar="SECONDS",
                        help="Stop after this many seconds of wall-clock time, counted from the start of the "
                             "process (parse, ground, search, attachments, outputs): exit 4 with the statistics "
                             f"so far, at the latest {watchdog.MARGIN:g} s after the limit even if an attachment "
                             "never returns.")
    parser.add_argument("--memory-limit", type=integer_at_least(1), default=None, metavar="MB",
                        help="Cap the process's address space at MB megabytes (Linux RLIMIT_AS): beyond it the "
                             "run ends with 'out of memory' and exit 5.")
    parser.add_argument("--plan-file", type=Path, default=None, metavar="FILE",
                        help="Write the plan here in IPC format: one (action arg ...) per line, then "
                             "'; cost = N'.")
    parser.add_argument("--anytime", action="store_true",
                        help="After the first plan, look for cheaper ones until the time limit (weighted A* with "
                             "weights 5, 3, 2, 1, pruning by the best cost, as LAMA does), or until the best is "
                             "proven optimal. With --plan-file FILE each better plan is written as it is found, "
                             "to FILE.1, FILE.2, ... (and the best to FILE at the end); its cost and time are "
                             "reported.")
    parser.add_argument("--json", dest="as_json", action="store_true",
                        help="Print only a JSON object with status, plan and statistics on stdout.")
    parser.add_argument("--validate", action="store_true",
                        help="Check the plan with unified-planning's plan validator and report the verdict.")
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="Print only the plan and the verdict, no statistics.")
    parser.add_argument("--attachments", dest="attachment_sources", action="append", default=[],
                        metavar="FILE_OR_MODULE",
                        help="Load attachment packages from a Python file or module (repeatable); installed "
                             "packages of the 'tamp.attachments' entry-point group are always available.")
    parser.add_argument("--resolution", dest="resolution_text", default="", metavar="PRED=N,...",
                        help="Samples per action for each condition checker, e.g. "
                             "can-move-pick=6,can-move-place=60 (the seed paper's '6 x 60'); others keep their "
                             "attachment's default.  'auto' (alone or first, e.g. auto,can-move-place=120) "
                             "deepens: one sample per checker first, doubled after each search without a plan, "
                             "up to those resolutions; memoised checks carry over.")
    parser.add_argument("--backtracking", default=None, choices=list(BACKTRACKERS), metavar="MODE",
                        help=f"Geometric backtracking [default: {DEFAULT_BACKTRACKING}]. "
                             + choices_help(BACKTRACKERS))
    parser.add_argument("--no-geometric-backtracking", action="store_true",
                        help="Same as --backtracking off: give an action up as soon as its own samples fail "
                             "(the seed paper's ablation).")
    parser.add_argument("--scene", type=Path, default=None, metavar="FILE",
                        help="Geometric scene file for the attachments (default: the problem's own, if any).")
    parser.add_argument("--render", dest="render_dir", type=Path, default=None, metavar="DIR",
                        help="Write pictures of the plan here (PNG key frames and an animated GIF), if the "
                             "attachments can draw.")
    parser.add_argument("--program", dest="program_file", type=Path, default=None, metavar="FILE",
                        help="Write the plan as a robot program (a Python script that replays it), if the "
                             "attachments can.")
    parser.add_argument("--option", dest="package_options", action="append", default=[], metavar="NAME=VALUE",
                        help="An option of the domain's attachment packages (repeatable), e.g. --option "
                             "placement=border for the robot package; 'tamp attachments' lists them.")
    parser.add_argument("--trace", action="store_true",
                        help="Record every checker attempt (step, cursor index, outcome) in --json.")
    parser.add_argument("--debug", action="store_true", help="Show a traceback for errors.")


def run(arguments: argparse.Namespace) -> None:
    solve_problem(**options_of(arguments))


def solve_problem(domain: Path | None, problem: Path | None, search: str | None, heuristic: str | None, weight: float,
                  time_limit: float | None, memory_limit: int | None, plan_file: Path | None, anytime: bool,
                  as_json: bool, validate: bool, quiet: bool, attachment_sources: tuple[str, ...],
                  resolution_text: str, backtracking: str | None, no_geometric_backtracking: bool,
                  scene: Path | None, render_dir: Path | None, program_file: Path | None,
                  package_options: tuple[str, ...], trace: bool, debug: bool) -> None:
    """Solve, print, and end the process with the exit code of the outcome."""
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
                print(f"Built-in example: {domain} {problem}" + (f" --scene {scene}" if scene else ""))
        # Before any work: a plan found for an output that cannot be written would be lost.
        check_output_paths(plan_file, program_file, render_dir,
                           {"DOMAIN": domain, "PROBLEM": problem, "--scene": scene})
        if memory_limit is not None:
            import tamp.grounding  # noqa: F401 -- with Fast Downward's modules, before the cap: compiling
            import tamp.loading  # noqa: F401 -- a module under it could be what runs out of memory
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
            print(json_text(result.to_json()))
        else:
            _print_human(result, quiet, verdict)
        for message in errors:
            print(f"error: {message}", file=sys.stderr)
        code = exit_codes.BY_STATUS[result.status]
        if errors:
            code = exit_codes.INPUT_ERROR  # the plan is printed above, but a file it was asked for is missing
        if verdict is not None and verdict.checked and not verdict.valid:
            code = exit_codes.INTERNAL_ERROR  # a plan we print must be valid: this is a bug
    if guard is not None:
        guard.finished(code)
    # Attachment packages and unified-planning (--validate) get the collector's last pass; a run
    # whose loading did not finish may have imported attachment packages.
    watchdog.end_process(code, collect_garbage=monitor.loaded is None or monitor.hybrid or validate)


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
        print(f"error: --plan-file {plan_file}: not written (time limit reached while {phase}); "
              f"the plan is printed on stdout", file=err)
    if as_json:
        print(json_text(result.to_json()), file=out)
        return
    if solved:
        print("Solution found.", file=out)
        for line in result.plan_lines():
            print(line, file=out)
        print(f"Time limit reached while {phase} (the plan above was found in time).", file=out)
    else:
        print(f"Time limit reached before a plan was found (while {phase}).", file=out)
    if not quiet:
        print(statistics_block(result.statistics, result.package_text), file=out)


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
        print(line, file=sys.stderr)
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
            print(f"plan {number}: cost {result.cost:g}, {len(result.plan)} steps, after "
                  f"{time.perf_counter() - started:.2f} s{written}", file=sys.stderr)

    return reached


def _print_human(result: PlanResult, quiet: bool, verdict) -> None:
    if result.status == "solved":
        print("Solution found.")
        for line in result.plan_lines():
            print(line)
    elif result.status == "unsolvable":
        print("No plan exists: the reachable search space was exhausted.")
    else:
        phase = result.statistics.get("timeout_phase")
        print("Time limit reached before a plan was found" + (f" (while {PHASES.get(phase, phase)})." if phase
                                                              else "."))
    for line in result.statistics.get("outputs", []):
        print(line)
    if verdict is not None and not verdict.checked:
        print(f"Plan not validated: {verdict.reason}")
    elif verdict is not None:
        print(f"Plan valid (unified-planning): {'yes' if verdict.valid else 'NO'}"
              + ("" if verdict.valid else f" -- {verdict.reason}"))
    if quiet:
        return
    print(statistics_block(result.statistics, result.package_text))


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
        + (" and lmcount" if stats["search"] in LAMA_ENGINES and stats["heuristic"] != "lmcount" else ""),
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
    turns = stats.get("goal_alternatives")
    if turns:
        exhausted = ", ".join(str(k) for k in turns["exhausted"]) or "none"
        solved = f"alternative {turns['solved']} solved" if turns["solved"] else "none solved"
        lines.append(f"Goal alternatives: {turns['alternatives']}, searched in turns: {solved} after "
                     f"{turns['turns']} turn(s); exhausted: {exhausted}.")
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
