"""``tamp compare`` as a Downward Lab experiment: one Lab run per planner, problem and repetition.

Each run is one command: the planner, timed by ``experiments.timed``, under the
wall-clock limit (Lab kills its whole process group there).  The parse step checks each
plan with unified-planning (``experiments.parsers``).  The steps are Lab's: build, start
(locally with ``--jobs`` processes, or as Slurm array jobs), parse, fetch, and the
reports: Lab's HTML table, then this project's CSV, JSON, table and plots.

The experiment is written as a script, ``<out>/experiment.py``, which rebuilds it from
``<out>/compare.json``: Lab's Slurm environment submits each step as a job that runs
that script with the step's name, and a user may run any step again from it
(``python <out>/experiment.py report``).
"""

from __future__ import annotations

import contextlib
import json
import logging
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from lab import tools
from lab.environments import LocalEnvironment, SlurmEnvironment
from lab.experiment import Experiment
from lab.fetcher import Fetcher

from experiments import SetupError
from experiments.parsers import PLANNER_COMMAND, make_parser
from experiments.progress import RunWatcher
from experiments.planners import (COPIED_DOMAIN, COPIED_PROBLEM, COPIES_TASK, PLANNERS, compile_own_bytecode,
                                  fast_downward_driver, planner_command)
from experiments.reports import (Findings, format_report, machine_description, records_from_properties, summarize,
                                 write_csv, write_json, write_plots)
from experiments.suite import find_tasks, natural_key

CONFIG_FILE = "compare.json"
SCRIPT_FILE = "experiment.py"
EXPERIMENT_DIR = "lab"  # Lab's experiment directory under the output folder; its eval dir is lab-eval


@dataclass
class SlurmSettings:
    """What Lab's Slurm environment needs; ``submit`` False writes the job files only."""

    partition: str | None = None
    qos: str | None = None
    memory_per_cpu: str = "3872M"
    time_limit_per_task: str = "0"
    cpus_per_task: int = 1
    export: list[str] = field(default_factory=lambda: ["PATH"])
    setup: str = ""
    submit: bool = True


@dataclass
class CompareConfig:
    bench_dir: str
    out_dir: str
    time_limit: float = 60.0
    memory_limit: int | None = None  # MiB per run (Lab's memory limit), None: none
    planners: list[str] = field(default_factory=lambda: list(PLANNERS))
    domains: list[str] | None = None
    max_problems: int | None = None
    repeat: int = 1
    tamp_options: list[str] = field(default_factory=list)
    jobs: int = 1
    slurm: SlurmSettings | None = None

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2) + "\n"

    @staticmethod
    def from_json(text: str) -> "CompareConfig":
        data = json.loads(text)
        slurm = data.pop("slurm")
        return CompareConfig(**data, slurm=None if slurm is None else SlurmSettings(**slurm))


class ClusterSlurmEnvironment(SlurmEnvironment):
    """Lab's Slurm environment for any cluster: partition, QOS and memory as given.

    With ``submit`` False the job files are written (to ``<experiment>-grid-steps``) and
    nothing is handed to ``sbatch``: what a cluster would run, to read or to submit by hand.
    """

    MAX_TASKS = 1000
    DEFAULT_PARTITION = "normal"
    DEFAULT_QOS = "normal"
    DEFAULT_MEMORY_PER_CPU = "3872M"

    def __init__(self, submit: bool = True, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.submit = submit
        self._unsubmitted = 0

    def _submit_job(self, job_file, dependency=None):  # type: ignore[override]
        if self.submit:
            return super()._submit_job(job_file, dependency)
        self._unsubmitted += 1
        logging.info(f"Not submitted (--no-submit): {job_file}")
        return f"unsubmitted-{self._unsubmitted}"


def experiment_path(config: CompareConfig) -> Path:
    return Path(config.out_dir) / EXPERIMENT_DIR


@dataclass(frozen=True)
class RunSpec:
    """One Lab run: a planner's command on one problem, and what the reports group it by."""

    algorithm: str
    domain: str  # the report's group (a benchmark domain, a Table 1 problem, ...)
    problem: str
    command: list[str]  # run in the run directory; "{domain}"/"{problem}" name the copies, if any
    domain_file: str  # the task's files, for the validator
    problem_file: str
    repeat: int = 1
    copies: bool = False  # copy the task's files into the run directory (as domain.pddl, problem.pddl)
    properties: tuple[tuple[str, Any], ...] = ()  # more static properties of the run
    planner: str = ""  # the program (tamp, fd, ...) when the algorithm's name says something else


def add_runs(experiment: Experiment, specs: Sequence[RunSpec], time_limit: float | None,
             memory_limit: int | None = None) -> None:
    """Each spec as a Lab run: its command timed by ``experiments.timed`` under the limits, and the parser."""
    for spec in specs:
        run = experiment.add_run()
        if spec.copies:
            run.add_resource("domain", spec.domain_file, COPIED_DOMAIN)
            run.add_resource("problem", spec.problem_file, COPIED_PROBLEM)
        run.add_command(PLANNER_COMMAND, [sys.executable, "-m", "experiments.timed", *spec.command],
                        wall_time_limit=time_limit, memory_limit=memory_limit, soft_stdout_limit=10 * 1024,
                        hard_stdout_limit=100 * 1024, soft_stderr_limit=1024, hard_stderr_limit=10 * 1024)
        for name, value in (("algorithm", spec.algorithm), ("domain", spec.domain), ("problem", spec.problem),
                            ("domain_file", spec.domain_file), ("problem_file", spec.problem_file),
                            ("repeat", spec.repeat), ("planner", spec.planner or spec.algorithm), *spec.properties):
            run.set_property(name, value)
        run.set_property("id", [spec.algorithm, spec.domain, spec.problem, f"run{spec.repeat}"])
    experiment.add_parser(make_parser())


def compare_specs(config: CompareConfig) -> list[RunSpec]:
    for planner in config.planners:
        if planner not in PLANNERS:
            raise SetupError(f"unknown planner '{planner}'; choose from {', '.join(PLANNERS)}")
    if "fd" in config.planners:
        fast_downward_driver()  # fail before the first run, not in the middle
    tasks = find_tasks(Path(config.bench_dir), config.domains, config.max_problems)
    if not tasks:
        raise SetupError(f"no <domain>/domain.pddl with problems found in {config.bench_dir}")
    specs = []
    for task in tasks:
        for planner in config.planners:
            domain, problem = str(task.domain_file), str(task.problem_file)
            # A file that cannot be read is named as it is: the planner's error is the run's result.
            copies = planner in COPIES_TASK and task.domain_file.is_file() and task.problem_file.is_file()
            command = planner_command(planner, "{domain}" if copies else domain, "{problem}" if copies else problem,
                                      config.time_limit, config.tamp_options)
            specs.extend(RunSpec(planner, task.domain, task.problem, command, domain, problem, repeat, copies)
                         for repeat in range(1, config.repeat + 1))
    return specs


def build_experiment(config: CompareConfig) -> Experiment:
    """The Lab experiment of ``config``: runs, parser and steps (module docstring)."""
    specs = compare_specs(config)
    if config.slurm is None:
        environment = LocalEnvironment(processes=config.jobs, randomize_task_order=False)
    else:
        settings = config.slurm
        environment = ClusterSlurmEnvironment(
            submit=settings.submit, partition=settings.partition, qos=settings.qos,
            memory_per_cpu=settings.memory_per_cpu, time_limit_per_task=settings.time_limit_per_task,
            cpus_per_task=settings.cpus_per_task, export=settings.export, setup=settings.setup)
    experiment = Experiment(path=str(experiment_path(config)), environment=environment)
    experiment.set_property("time_limit", config.time_limit)
    add_runs(experiment, specs, config.time_limit, config.memory_limit)
    experiment.add_step("build", experiment.build)
    experiment.add_step("start", experiment.start_runs)
    experiment.add_step("parse", experiment.parse)
    experiment.add_fetcher(name="fetch", merge=False)
    experiment.add_step("report", report_step, config, Path(experiment.eval_dir))
    return experiment


def lab_html_report(eval_dir: Path) -> Path:
    """Lab's own HTML table of the runs (coverage, time, plan length and cost, per domain)."""
    from downward.reports.absolute import AbsoluteReport

    outfile = eval_dir / "report.html"
    with _lab_log_on_stderr():
        report = AbsoluteReport(attributes=["coverage", "wall_time", "plan_length", "plan_cost", "status"])
        report(str(eval_dir), str(outfile))
    return outfile


def findings_of(config: CompareConfig, eval_dir: Path) -> Findings:
    records = records_from_properties(eval_dir / "properties")
    order = {planner: k for k, planner in enumerate(config.planners)}  # the runs in the order asked for
    records.sort(key=lambda r: (natural_key(r.domain), natural_key(r.problem), order.get(r.planner, len(order)),
                                r.run))
    return Findings(list(config.planners), config.time_limit, config.repeat, list(config.tamp_options),
                    machine_description(), records, summarize(records, config.time_limit))


def write_reports(config: CompareConfig, eval_dir: Path) -> Findings:
    """Lab's HTML report, then results.csv, results.json, report.txt and the plots in the output folder."""
    out = Path(config.out_dir)
    lab_html_report(eval_dir)
    findings = findings_of(config, eval_dir)
    write_csv(findings, out / "results.csv")
    write_json(findings, out / "results.json")
    (out / "report.txt").write_text(format_report(findings) + "\n")
    write_plots(findings, out)
    return findings


def report_step(config: CompareConfig, eval_dir: Path) -> None:
    """The report step: Lab counts anything a step returns as its failure."""
    print(format_report(write_reports(config, eval_dir)))


def write_experiment_script(config: CompareConfig) -> Path:
    """``<out>/compare.json`` and ``<out>/experiment.py`` (module docstring)."""
    out = Path(config.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / CONFIG_FILE).write_text(config.to_json())
    root = Path(__file__).resolve().parents[1]
    script = out / SCRIPT_FILE
    script.write_text(
        '"""A Downward Lab experiment written by `tamp compare`: python experiment.py --all, or a step\'s name."""\n'
        "import sys\n"
        "from pathlib import Path\n\n"
        f"sys.path.insert(0, {str(root)!r})  # the planner's checkout or installation\n"
        "from experiments.lab_experiment import CompareConfig, build_experiment\n\n"
        "config = CompareConfig.from_json((Path(__file__).parent / 'compare.json').read_text())\n"
        "build_experiment(config).run_steps()\n")
    return script


def clear_previous(config: CompareConfig) -> None:
    """Lab asks before it overwrites an experiment; ``tamp compare`` owns these folders and replaces them."""
    path = experiment_path(config)
    for folder in (path, Path(f"{path}-eval"), Path(f"{path}-grid-steps")):
        if folder.exists():
            shutil.rmtree(folder)


def run_locally(config: CompareConfig) -> Findings:
    """Every step in this process; a line per run ended, and Lab's log, go to stderr."""
    clear_previous(config)
    with _lab_log_on_stderr():
        experiment = build_experiment(config)
    return write_reports(config, run_here(experiment))


def run_here(experiment: Experiment) -> Path:
    """Build, run (one line per run ended), parse and fetch ``experiment`` in this process; its eval dir."""
    compile_own_bytecode()
    with _lab_log_on_stderr():
        experiment.build()
        # Lab's local job script (its own lines, one per run started, are left out).
        with RunWatcher(Path(experiment.path), len(experiment.runs)):
            subprocess.run([tools.get_python_executable(), LocalEnvironment.EXP_RUN_SCRIPT], cwd=experiment.path,
                           stdout=subprocess.DEVNULL, check=False)  # a failed run is in its properties
        experiment.parse()
        Fetcher()(experiment.path, experiment.eval_dir, merge=False)
    return Path(experiment.eval_dir)


def run_specs_here(specs: Sequence[RunSpec], folder: Path, time_limit: float | None) -> list[dict[str, Any]]:
    """``specs`` as one local Lab experiment in ``folder/lab``, one run at a time; each run's properties."""
    with _lab_log_on_stderr():
        experiment = Experiment(path=str(folder / EXPERIMENT_DIR),
                                environment=LocalEnvironment(processes=1, randomize_task_order=False))
    add_runs(experiment, specs, time_limit)
    return list(json.loads((run_here(experiment) / "properties").read_text()).values())


def _lab_log_on_stderr() -> contextlib.AbstractContextManager:
    """Lab sets its logging up again (to stdout) in the experiment, the fetcher and the report;
    done with stdout sent to stderr, its lines stay off stdout, which is for the table."""
    return contextlib.redirect_stdout(sys.stderr)


def slurm_job_files(config: CompareConfig) -> list[Path]:
    """The job files Lab's Slurm environment wrote for the experiment (after its steps were 'run')."""
    folder = Path(f"{experiment_path(config)}-grid-steps")
    return sorted(path for path in folder.iterdir() if path.is_file() and not path.suffix) if folder.is_dir() else []


__all__ = ["CompareConfig", "SlurmSettings", "RunSpec", "add_runs", "build_experiment", "run_locally", "run_here",
           "run_specs_here",
           "write_experiment_script", "clear_previous", "slurm_job_files", "findings_of", "write_reports"]
