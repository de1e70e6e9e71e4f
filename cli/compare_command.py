"""``tamp compare BENCH_DIR``: tamp vs Fast Downward lama-first vs pyperplan, as a Downward Lab experiment.

The experiment lives in the optional package ``experiments`` (extra ``compare``), imported
only when the command runs: every ``tamp`` invocation imports this module, and ``tamp
solve`` must start fast.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from cli.arguments import UsageError, existing_folder, folder_path, integer_at_least, number_at_least, options_of

DEFAULT_PLANNERS = "tamp,fd,pyperplan"
RUN_ERROR_EXIT = 1  # some run ended in an error; usage errors exit 2
MISSING_EXTRA_EXIT = 1


def _names(value: str | None) -> list[str] | None:
    if value is None:
        return None
    return [name.strip() for name in value.split(",") if name.strip()]


DESCRIPTION = """\
Run tamp, Fast Downward and pyperplan on every BENCH_DIR/<domain>/domain.pddl and its problems.

It is a Downward Lab experiment: each run is a process of its own under the same limits,
timed from launch to exit; Lab's parse step then checks each plan with unified-planning's
validator (never in the planner's process), and a plan counts only if valid.  A line per
run as it ends goes to stderr, the table per domain and the summary to stdout.

Needs the optional extra: pip install 'tamp-planner[compare]'."""

EXIT_STATUS = """\
Exit status: 0 when every run ended with a plan, a proof that none exists or at the time
limit; 1 when some run ended in an error (it could not read its input, crashed, printed a
plan that unified-planning rejects, ...) or the extra is missing; 2 for bad options."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.epilog = EXIT_STATUS
    parser.add_argument("bench_dir", type=existing_folder, metavar="BENCH_DIR",
                        help="A folder of <domain>/domain.pddl and their problems.")
    parser.add_argument("--time-limit", type=number_at_least(0.1), default=60.0, metavar="SECONDS",
                        help="Wall-clock limit of every run, the same for all planners (Lab kills the process "
                             "group) [default: 60].")
    parser.add_argument("--memory-limit", type=integer_at_least(1), default=None, metavar="MB",
                        help="Memory limit of every run (Lab's; the run is killed above it).")
    parser.add_argument("--planners", default=DEFAULT_PLANNERS,
                        help="Comma-separated planners to run: tamp, fd (Fast Downward lama-first), pyperplan "
                             "(GBFS, hFF), task-first (for domains with attachments: lama-first on the symbolic "
                             "task, then that one plan refined with the attachments, no symbolic backtracking) "
                             f"[default: {DEFAULT_PLANNERS}].")
    parser.add_argument("--domains", default=None, help="Comma-separated domain folders of BENCH_DIR (default: all).")
    parser.add_argument("--max-problems", type=integer_at_least(1), default=None, metavar="N",
                        help="Only the first N problems of each domain (natural file-name order).")
    parser.add_argument("--out", dest="out_dir", type=folder_path, default=None, metavar="DIR",
                        help="Keep the Lab experiment (DIR/lab), Lab's HTML report (DIR/lab-eval/report.html), "
                             "results.csv, results.json, report.txt and the plots (coverage.png, "
                             "scatter-tamp-*.png) in DIR. Default: a temporary folder, removed at the end "
                             "(required with --slurm).")
    parser.add_argument("--repeat", type=integer_at_least(1), default=1, metavar="K",
                        help="Run each planner K times per problem and report the median time [default: 1].")
    parser.add_argument("--jobs", type=integer_at_least(1), default=1, metavar="N",
                        help="Runs at the same time on this machine (Lab's local environment). More than 1 makes "
                             "the times of a shared machine noisier [default: 1].")
    parser.add_argument("--tamp-option", dest="tamp_options", action="append", default=[], metavar="OPTION",
                        help="Pass OPTION to `tamp solve`; repeatable, split like a shell: "
                             '--tamp-option="--search gbfs".')
    parser.add_argument("--slurm", action="store_true",
                        help="Run on a Slurm cluster instead: DIR/experiment.py is written and its steps are "
                             "submitted with sbatch as dependent jobs (Lab's Slurm environment); read the results "
                             "later with `python DIR/experiment.py report`.")
    parser.add_argument("--partition", default=None, help="Slurm partition (with --slurm).")
    parser.add_argument("--qos", default=None, help="Slurm quality of service (with --slurm).")
    parser.add_argument("--memory-per-cpu", default="3872M",
                        help="Slurm memory per core (with --slurm) [default: 3872M].")
    parser.add_argument("--time-limit-per-task", default="0",
                        help="Slurm wall-clock limit of one array task, e.g. 24:00:00; 0 for none (with --slurm) "
                             "[default: 0].")
    parser.add_argument("--slurm-setup", default="",
                        help="Bash lines the Slurm jobs run first, e.g. 'module load python'.")
    parser.add_argument("--no-submit", action="store_true",
                        help="With --slurm: write the job files (DIR/lab-grid-steps) without calling sbatch.")


def run(arguments: argparse.Namespace) -> None:
    compare(**options_of(arguments))


def compare(bench_dir: Path, time_limit: float, memory_limit: int | None, planners: str, domains: str | None,
            max_problems: int | None, out_dir: Path | None, repeat: int, jobs: int, tamp_options: tuple[str, ...],
            slurm: bool, partition: str | None, qos: str | None, memory_per_cpu: str, time_limit_per_task: str,
            slurm_setup: str, no_submit: bool) -> None:
    """Run the experiment, print the report, and exit 1 if some run ended in an error."""
    try:
        from experiments import SetupError
        from experiments.lab_experiment import CompareConfig, SlurmSettings, run_locally
        from experiments.planners import PLANNERS
        from experiments.reports import format_report
    except ImportError as error:
        from experiments import EXTRA_HINT

        print(f"error: tamp compare needs the optional extra 'compare' ({error.name} is missing): {EXTRA_HINT}",
              file=sys.stderr)
        sys.exit(MISSING_EXTRA_EXIT)
    chosen = _names(planners) or []
    unknown = [name for name in chosen if name not in PLANNERS]
    if unknown or not chosen:
        raise UsageError(f"argument --planners: choose from {', '.join(PLANNERS)}")
    if jobs > (os.cpu_count() or 1):
        raise UsageError(f"argument --jobs: this machine has {os.cpu_count()} core(s)")
    if no_submit and not slurm:
        raise UsageError("--no-submit is an option of --slurm")
    if slurm and out_dir is None:
        raise UsageError("--slurm needs --out DIR: the cluster writes the results there")
    passthrough = [word for option in tamp_options for word in shlex.split(option)]
    temporary = out_dir is None
    out = Path(tempfile.mkdtemp(prefix="tamp-compare-")) if temporary else out_dir.absolute()
    settings = SlurmSettings(partition=partition, qos=qos, memory_per_cpu=memory_per_cpu,
                             time_limit_per_task=time_limit_per_task, setup=slurm_setup,
                             submit=not no_submit) if slurm else None
    # Runs happen in Lab's run directories: relative paths are resolved here.
    config = CompareConfig(bench_dir=str(bench_dir.absolute()), out_dir=str(out), time_limit=time_limit,
                           memory_limit=memory_limit, planners=chosen, domains=_names(domains),
                           max_problems=max_problems, repeat=repeat, tamp_options=passthrough, jobs=jobs,
                           slurm=settings)
    try:
        if slurm:
            _submit(config)
            return
        try:
            findings = run_locally(config)
        except SetupError as error:
            raise UsageError(str(error)) from None
        except RuntimeError as error:
            _fail(str(error))
        print(format_report(findings))
        if not temporary:
            print(f"\nResults: {out / 'results.csv'}, {out / 'results.json'}, {out / 'report.txt'}, "
                       f"{out / 'coverage.png'}; Lab's report: {out / 'lab-eval' / 'report.html'}")
    finally:
        if temporary:
            shutil.rmtree(out, ignore_errors=True)
    errors = findings.errors
    if errors:
        first = errors[0]
        print(f"error: {len(errors)} of {len(findings.records)} runs ended in an error, so the comparison is "
              f"incomplete; the first: {first.planner} on {first.domain}/{first.problem}: "
              f"{first.note or 'exit code ' + str(first.exit_code)}", file=sys.stderr)
        sys.exit(RUN_ERROR_EXIT)


def _submit(config) -> None:
    """Write DIR/experiment.py and let Lab submit its steps (or only write the job files)."""
    from experiments.lab_experiment import clear_previous, slurm_job_files, write_experiment_script

    clear_previous(config)
    script = write_experiment_script(config)
    if config.slurm.submit and shutil.which("sbatch") is None:
        _fail("sbatch is not on PATH: run this on the cluster's login node, or write the job files only with "
              f"--no-submit (the experiment script is {script})")
    done = subprocess.run([sys.executable, str(script), "--all"], stdout=sys.stderr)
    if done.returncode != 0:
        _fail(f"Lab's Slurm submission failed (exit {done.returncode}); see above")
    jobs = slurm_job_files(config)
    verb = "Submitted" if config.slurm.submit else "Wrote (not submitted)"
    print(f"{verb} {len(jobs)} Slurm job(s): " + ", ".join(str(job) for job in jobs))
    print(f"When they have run: the results are in {config.out_dir} "
          f"(again: python {script} report)")


def _fail(message: str) -> None:
    """A failure of the experiment itself (not of a run, not of the options): exit 1."""
    print(f"error: {message}", file=sys.stderr)
    sys.exit(RUN_ERROR_EXIT)
