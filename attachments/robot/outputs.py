"""The robot package's plan outputs: what `--program` and `--render` write.

The planner hands a found plan to the package's plan-output hook; this is
that hook's body. It writes only what the options ask for and returns one
line per thing written, for the command line to print. A plan that cannot
be written (a name that is not a plain name, Pillow missing) gives a line
saying so instead of losing the plan that was found.
"""

from __future__ import annotations

from pathlib import Path

from attachments.robot.program import ProgramError, write_program
from tamp.attachment import SolvedPlan


def plan_outputs(plan: SolvedPlan) -> list[str]:
    """Write the robot program (option "program": a file) and the pictures
    (option "render": a directory) of a solved plan."""
    options = plan.context.options
    lines: list[str] = []
    if options.get("program"):
        target = Path(options["program"])
        try:
            write_program(plan, target)
        except ProgramError as error:
            lines.append(f"robot program: not written: {error}")
        else:
            lines.append(f"robot program: {target} (run: python {target})")
    if options.get("render"):
        lines.append(_render(plan, Path(options["render"])))
    return lines


def _render(plan: SolvedPlan, out_dir: Path) -> str:
    try:
        from attachments.robot.render import render_plan  # imports Pillow lazily
        files = render_plan(plan, out_dir)
    except ImportError as error:
        return f"pictures: not written: {error} (pip install pillow)"
    except ProgramError as error:
        return f"pictures: not written: {error}"
    pngs = [path for path in files if path.suffix == ".png"]
    gifs = [path.name for path in files if path.suffix == ".gif"]
    return f"pictures: {out_dir}/ ({len(pngs)} PNG key frames, {', '.join(gifs)})"
