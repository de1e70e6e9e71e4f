"""The ``(:modules ...)`` section of a domain: which predicates are external, and who decides them.

It follows TFD/M's module declarations::

    (:modules
      (can-place ?d - disc ?t - tray conditionchecker trays.can-place)
      (is-placed ?d - disc ?t - tray effect trays.is-placed))

Each entry repeats the predicate's typed parameters, says ``conditionchecker``,
``effect`` or ``observer`` (an ordinary fluent whose initial atoms the attachment decides
from the initial geometric state), and names the implementation: a registered attachment (``package.predicate``,
see ``tamp attachments``) or a Python path ``package.module:callable``.  The predicates
are also declared in ``:predicates`` as usual, so once this section is removed the file is
plain PDDL that any reader (unified-planning included) accepts.
"""

from __future__ import annotations

from dataclasses import dataclass

from tamp.attachment import CHECKER, EFFECT, OBSERVER
from tamp.sexpr import Block, InputError, Location, Word, location_of

SECTION = ":modules"
KINDS = {"conditionchecker": CHECKER, "effect": EFFECT, "observer": OBSERVER}


@dataclass(frozen=True)
class ModuleDeclaration:
    predicate: str
    parameter_types: tuple[str, ...]
    kind: str
    implementation: str  # as written (case kept): a registered name or "module:callable"
    where: Location | None


def split_modules(domain: Block) -> tuple[Block, list[ModuleDeclaration]]:
    """The domain without its ``(:modules ...)`` section, and the declarations it held."""
    kept = Block(domain.where)
    declarations: list[ModuleDeclaration] = []
    for part in domain:
        if isinstance(part, list) and part and part[0] == SECTION:
            declarations.extend(_declaration(entry) for entry in part[1:])
        else:
            kept.append(part)
    seen: dict[str, ModuleDeclaration] = {}
    for declaration in declarations:
        if declaration.predicate in seen:
            raise InputError(f"predicate '{declaration.predicate}' is declared twice in (:modules ...)",
                             declaration.where)
        seen[declaration.predicate] = declaration
    return kept, declarations


def _declaration(entry: object) -> ModuleDeclaration:
    syntax = "(PREDICATE ?x - type ... conditionchecker|effect|observer IMPLEMENTATION)"
    if not isinstance(entry, list) or len(entry) < 3 or not all(isinstance(w, Word) for w in entry):
        raise InputError(f"a (:modules ...) entry must look like {syntax}", location_of(entry))
    predicate, *middle, kind, implementation = entry
    if implementation in KINDS:
        raise InputError(f"the module entry for '{predicate}' ends with '{implementation}': the implementation "
                         f"(a registered name or module:callable) is missing after it", implementation.where)
    if kind not in KINDS:
        raise InputError(f"expected 'conditionchecker', 'effect' or 'observer' before '{implementation.raw}' "
                         f"in the module entry for '{predicate}', found '{kind}'", kind.where)
    types: list[str] = []
    pending = 0
    position = 0
    while position < len(middle):
        word = middle[position]
        if word == "-":
            if position + 1 >= len(middle):
                raise InputError("a '-' must be followed by a type", word.where)
            types.extend([str(middle[position + 1])] * pending)
            pending = 0
            position += 2
            continue
        if not word.startswith("?"):
            raise InputError(f"expected a parameter like ?x in the module entry for '{predicate}', "
                             f"found '{word}'", word.where)
        pending += 1
        position += 1
    types.extend(["object"] * pending)
    return ModuleDeclaration(str(predicate), tuple(types), KINDS[kind], implementation.raw, predicate.where)
