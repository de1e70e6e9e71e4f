"""Initial atoms of observed fluents: decided by an attachment from the initial geometric
state instead of read from the problem's ``:init``.

A problem file and its scene can disagree about where things are (the RA-L 2018
blocksworld's files put a block on a tray that the scene has on the table).  A planner
that believed the file would search for a plan in a world that is not there, and the
geometry would reject every plan that leans on the wrong facts, after a long search.  So a
domain may declare a fluent ``observer`` in ``(:modules ...)``: its initial atoms, over
every tuple of objects of the declared types, are the observer's verdicts, and each atom
that differs from the file is reported.  The fluent is otherwise ordinary (actions add and
delete it; the goal may mention it).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from itertools import product
from typing import Any

from fast_downward.translate import pddl

from tamp.attachment import Attachment


def objects_of_type(task: pddl.Task, type_name: str) -> list[str]:
    """The task's objects (constants included) of `type_name` or one of its subtypes."""
    parents = {str(t.name): (str(t.basetype_name) if t.basetype_name else None) for t in task.types}

    def is_a(name: str) -> bool:
        seen: set[str] = set()
        while name and name not in seen:
            if name == type_name:
                return True
            seen.add(name)
            name = parents.get(name) or ""
        return type_name == "object"

    return sorted(str(obj.name) for obj in task.objects if is_a(str(obj.type_name)))


def observe_init(task: pddl.Task, observers: dict[str, tuple[Attachment, tuple[str, ...]]], geometry: Any,
                 call: Callable[[Attachment, tuple[str, ...]], bool]) -> list[str]:
    """Replace the initial atoms of every observed predicate in ``task.init`` (in place) by
    the observer's verdicts (``call(attachment, args)``); one warning per changed atom."""
    notes = []
    for predicate, (attachment, types) in sorted(observers.items()):
        written = {tuple(atom.args) for atom in task.init
                   if isinstance(atom, pddl.Atom) and atom.predicate == predicate}
        observed = {args for args in product(*(objects_of_type(task, t) for t in types)) if call(attachment, args)}
        for args in sorted(written - observed):
            notes.append(_note(predicate, args, "the problem says it holds but", attachment, "does not see it"))
        for args in sorted(observed - written):
            notes.append(_note(predicate, args, "the problem does not say it but", attachment, "sees it"))
        task.init = [atom for atom in task.init
                     if not (isinstance(atom, pddl.Atom) and atom.predicate == predicate)]
        task.init.extend(pddl.Atom(predicate, list(args)) for args in sorted(observed))
    return notes


def _note(predicate: str, args: Iterable[str], said: str, attachment: Attachment, seen: str) -> str:
    atom = "(" + " ".join((predicate, *args)) + ")"
    return f"warning: initial state: {atom}: {said} {attachment.name} {seen} in the scene; the scene is followed"
