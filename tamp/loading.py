"""Domain and problem files -> a ground ``Task``, timed step by step.

Why the Fast Downward translator and not unified-planning's reader and grounder: on the
same files it is one to two orders of magnitude faster (figures in the README), and
``tamp solve`` must start in well under a second.  unified-planning stays the model of
record for validation, writing PDDL back, and the engine interface (see ``tamp.up_bridge``).

Large inputs: the files are read lean (shared plain words, ``tamp.sexpr``) and read
again with located words only when a mistake must be pointed at; Python's garbage
collector is paused while the millions of objects of a large task are made; and an
optional deadline stops reading, parsing and grounding soon after it has passed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Union

from tamp.records import Record
from tamp.sexpr import (MAX_NESTING, Block, Check, InputError, collector_paused, no_deadline, parse_file,
                        recursion_room)

if TYPE_CHECKING:
    from fast_downward.translate import pddl

    from tamp.binding import Bindings
    from tamp.search.base import Deadline as BaseDeadline
    from tamp.task import Task

MODULES = ":modules"


class LoadTimes(Record):
    _fields = ("parse", "ground")

    def __init__(self, parse: float = 0.0, ground: float = 0.0) -> None:
        self.parse = parse
        self.ground = ground


class LoadedTask(Record):
    _fields = ("task", "domain", "problem", "times", "bindings", "objects", "init_atoms", "goal_atoms",
               "goal_alternatives")

    def __init__(self, task: "Task", domain: Block, problem: Block, times: LoadTimes | None = None,
                 bindings: "Bindings | None" = None, objects: dict[str, str] | None = None,
                 init_atoms: frozenset[tuple[str, ...]] = frozenset(),
                 goal_atoms: frozenset[tuple[str, ...]] = frozenset(),
                 goal_alternatives: tuple[frozenset[tuple[str, ...]], ...] = ()) -> None:
        self.task = task
        self.domain = domain  # without its (:modules ...) section
        self.problem = problem
        self.times = LoadTimes() if times is None else times
        self.bindings = bindings  # set when the domain declares external predicates
        self.objects: dict[str, str] = {} if objects is None else objects  # object name -> type name
        self.init_atoms = init_atoms
        self.goal_atoms = goal_atoms
        self.goal_alternatives = goal_alternatives


def read_files(domain_path: str | Path, problem_path: str | Path, located: bool = True,
               check: Check = no_deadline) -> tuple[Block, Block]:
    """Both files as blocks; ``located`` False gives the lean reading (see ``tamp.sexpr``)."""
    domain = parse_file(domain_path, located, check)
    problem = parse_file(problem_path, located, check)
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


DeadlineLike = Union["BaseDeadline", float, None]


def deadline_check(deadline: DeadlineLike) -> Check:
    """A function that raises ``SearchTimeout`` once ``deadline`` has passed.

    ``deadline`` is a ``tamp.search.base.Deadline`` (its ``end`` is read, so that loading
    neither consumes its call count nor triggers its progress reports), an absolute
    ``time.perf_counter()`` value, or None for no limit.
    """
    end = deadline if deadline is None or isinstance(deadline, int | float) else deadline.end
    if end is None:
        return no_deadline
    from tamp.search.base import SearchTimeout

    def check() -> None:
        if time.perf_counter() > end:
            raise SearchTimeout
    return check


def load(domain_path: str | Path, problem_path: str | Path, attachment_sources: tuple[str, ...] = (),
         deadline: DeadlineLike = None, before_grounding: "Callable[[ParsedTask], None] | None" = None
         ) -> LoadedTask:
    """Read, bind external predicates (if the domain declares any) and ground.

    ``before_grounding(parsed)``, if given, runs between binding and grounding: it may change
    ``parsed.fd_task``'s initial state (observed fluents, ``tamp.observation``).

    With a ``deadline`` (see ``deadline_check``) reading, parsing and grounding stop with
    ``tamp.search.base.SearchTimeout`` soon after it has passed.  Bad input raises
    ``InputError``, also when it is so deeply nested that a pass runs out of stack.
    """
    from tamp import grounding  # imported here: the Fast Downward modules are the slow part of start-up

    from tamp.search.base import SearchTimeout

    check = deadline_check(deadline)
    start = time.perf_counter()
    timed_out = out_of_memory = False
    with collector_paused(), recursion_room():
        try:
            front = _front_end(domain_path, problem_path, attachment_sources, check)
            if before_grounding is not None:
                before_grounding(front)
            parsed = time.perf_counter()
            grounding.prepare(front.fd_task, check)
            # Actions whose only effects are external must survive grounding; Fast Downward drops no-ops.
            task = grounding.ground(front.fd_task, keep_no_ops=front.bindings is not None, check=check)
        except RecursionError:
            # MAX_NESTING and recursion_room should make this impossible; if not, it is still the input's depth.
            raise InputError(f"{domain_path}, {problem_path}: formulas nested too deeply to process "
                             f"(at most {MAX_NESTING} levels of parentheses are read)") from None
        except SearchTimeout:
            # Raised again below: the frames of the interrupted pass, and the millions of objects
            # they may hold, are let go here, while the collector is still off (else it would
            # scan them all once more before they go).
            timed_out = True
        except MemoryError:
            # Also raised again below, once the frames have let their objects go: leaving the
            # context managers with the memory still full made CPython lose the error now and
            # then ("SystemError: error return without exception set") under --memory-limit.
            out_of_memory = True
    if timed_out:
        raise SearchTimeout
    if out_of_memory:
        raise MemoryError("parsing and grounding the problem")
    grounded = time.perf_counter()
    return LoadedTask(task, front.domain, front.problem, LoadTimes(parse=parsed - start, ground=grounded - parsed),
                      front.bindings, front.objects, front.init_atoms, front.goal_atoms, front.goal_alternatives)


class ParsedTask(Record):
    _fields = ("fd_task", "domain", "problem", "bindings", "objects", "init_atoms", "goal_atoms",
               "goal_alternatives")

    def __init__(self, fd_task: "pddl.Task", domain: Block, problem: Block, bindings: "Bindings | None",
                 objects: dict[str, str], init_atoms: frozenset[tuple[str, ...]],
                 goal_atoms: frozenset[tuple[str, ...]],
                 goal_alternatives: tuple[frozenset[tuple[str, ...]], ...] = ()) -> None:
        self.fd_task = fd_task
        self.domain = domain
        self.problem = problem
        self.bindings = bindings
        self.objects = objects
        self.init_atoms = init_atoms
        self.goal_atoms = goal_atoms
        self.goal_alternatives = goal_alternatives


def _front_end(domain_path: str | Path, problem_path: str | Path, attachment_sources: tuple[str, ...],
               check: Check) -> ParsedTask:
    """Read and parse, lean first; read again located only to report a mistake at its place.

    A domain with a ``(:modules ...)`` section is read located from the start: binding its
    attachments needs the words as written (implementation names keep their case) and
    points at them, and such tasks are small.
    """
    domain = parse_file(domain_path, located=False, check=check)
    if _has_modules(domain):
        return _parse(*read_files(domain_path, problem_path, True, check), attachment_sources, check)
    _expect_define(domain, "domain")
    problem = parse_file(problem_path, located=False, check=check)
    _expect_define(problem, "problem")
    try:
        return _parse(domain, problem, attachment_sources, check)
    except InputError as error:
        lean_error = error
    # Only the file the mistake is in needs its words located, when the lean message knows
    # which: a mistake in a small domain does not make a 50 MB problem be read again.
    file = lean_error.where.file if lean_error.where is not None else None
    from tamp.search.base import SearchTimeout
    try:
        if file != str(Path(problem_path)):
            domain = parse_file(domain_path, located=True, check=check)
        if file != str(Path(domain_path)):
            problem = parse_file(problem_path, located=True, check=check)
        _parse(domain, problem, attachment_sources, check)
    except SearchTimeout:
        raise lean_error from None  # no time left to find the exact place: the message without it
    raise lean_error  # not reached: both readings give the same lists, so the same mistake


def _has_modules(domain: Block) -> bool:
    """Whether the domain has a ``(:modules ...)`` section (external predicates)."""
    return any(isinstance(part, list) and part and part[0] == MODULES for part in domain)


def _parse(domain: Block, problem: Block, attachment_sources: tuple[str, ...], check: Check) -> ParsedTask:
    from tamp import parsing

    declarations: list = []
    if _has_modules(domain):
        from tamp.modules import split_modules  # (and the attachment API): classical runs need neither

        domain, declarations = split_modules(domain)
    fd_task = parsing.parse_task(domain, problem, check)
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
    return ParsedTask(fd_task, domain, problem, bindings, objects, init_atoms, goal_atoms, goal_alternatives(fd_task.goal))


def goal_alternatives(goal: "pddl.Condition") -> tuple[frozenset[tuple[str, ...]], ...]:
    """The positive atoms of each alternative of a goal ``(or (and ...) ...)``; () for a goal
    of any other shape."""
    from fast_downward.translate import pddl

    if not isinstance(goal, pddl.Disjunction):
        return ()
    alternatives = []
    for part in goal.parts:
        literals = part.parts if isinstance(part, pddl.Conjunction) else (part,)
        if not all(isinstance(literal, pddl.Literal) for literal in literals):
            return ()
        alternatives.append(frozenset((lit.predicate, *lit.args) for lit in literals if not lit.negated))
    return tuple(alternatives)
