"""Domain and problem files -> a ground ``Task``, timed step by step.

Why the Fast Downward translator and not unified-planning's reader and grounder: on the
same files it is one to two orders of magnitude faster (figures in the README), and
``tamp solve`` must start in well under a second.  unified-planning stays the model of
record for validation, writing PDDL back, and the engine interface (see ``tamp.up_bridge``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from tamp.sexpr import Block, InputError, parse_file

if TYPE_CHECKING:
    from tamp.binding import Bindings
    from tamp.task import Task


@dataclass
class LoadTimes:
    parse: float = 0.0
    ground: float = 0.0


@dataclass
class LoadedTask:
    task: "Task"
    domain: Block  # without its (:modules ...) section
    problem: Block
    times: LoadTimes = field(default_factory=LoadTimes)
    bindings: "Bindings | None" = None  # set when the domain declares external predicates
    objects: dict[str, str] = field(default_factory=dict)  # object name -> type name
    init_atoms: frozenset[tuple[str, ...]] = frozenset()
    goal_atoms: frozenset[tuple[str, ...]] = frozenset()


def read_files(domain_path: str | Path, problem_path: str | Path) -> tuple[Block, Block]:
    domain = parse_file(domain_path)
    problem = parse_file(problem_path)
    _expect_define(domain, "domain")
    _expect_define(problem, "problem")
    return domain, problem


def _expect_define(block: Block, kind: str) -> None:
    header = block[1] if len(block) > 1 else None
    if not (block and block[0] == "define" and isinstance(header, list) and header and header[0] == kind):
        found = "a problem" if kind == "domain" and isinstance(header, list) and header and header[0] == "problem" \
            else "a domain" if kind == "problem" and isinstance(header, list) and header and header[0] == "domain" \
            else "something else"
        raise InputError(f"expected a {kind} file starting '(define ({kind} NAME)', found {found}", block.where)


def load(domain_path: str | Path, problem_path: str | Path, attachment_sources: tuple[str, ...] = ()) -> LoadedTask:
    """Read, bind external predicates (if the domain declares any) and ground."""
    from tamp import grounding, parsing  # imported here: the Fast Downward modules are the slow part of start-up
    from tamp.modules import split_modules

    start = time.perf_counter()
    domain, problem = read_files(domain_path, problem_path)
    domain, declarations = split_modules(domain)
    fd_task = parsing.parse_task(domain, problem)
    objects = {obj.name: str(obj.type_name) for obj in fd_task.objects}
    init_atoms = frozenset((atom.predicate, *atom.args) for atom in fd_task.init
                           if hasattr(atom, "predicate") and atom.predicate != "=")
    goal_parts = getattr(fd_task.goal, "parts", None) or [fd_task.goal]
    goal_atoms = frozenset((lit.predicate, *lit.args) for lit in goal_parts
                           if hasattr(lit, "predicate") and not lit.negated)
    bindings = None
    if declarations:
        from tamp.binding import bind
        from tamp.registry import discover
        bindings = bind(fd_task, declarations, discover(attachment_sources), domain, problem)
    parsed = time.perf_counter()
    grounding.prepare(fd_task)
    # Actions whose only effects are external must survive grounding; Fast Downward drops no-ops.
    task = grounding.ground(fd_task, keep_no_ops=bindings is not None)
    grounded = time.perf_counter()
    return LoadedTask(task, domain, problem, LoadTimes(parse=parsed - start, ground=grounded - parsed),
                      bindings, objects, init_atoms, goal_atoms)
