"""Parsed PDDL -> text that unified-planning 1.3's ``PDDLReader`` accepts.

Fast Downward, pyperplan and our own reader load files that UP's stricter grammar
rejects; validation and the UP engine still need UP to read them.  The differences met
so far, each handled here:

* words glued to a variable, ``(aircraft?a)``: ``tamp.sexpr`` already splits them and we
  write every word separated by a space;
* a predicate or function declaration that repeats a parameter name, as logistics00's
  ``(in ?obj ?obj)``: UP keeps one parameter per distinct name and then reports an arity
  mismatch, so repeated names are renamed (``?obj``, ``?obj2``); a declaration's parameter
  names mean nothing outside it, so this changes nothing else;
* our ``(:modules ...)`` domain section (semantic attachments), which is no PDDL and which
  UP does not know: dropped, and with it every atom of an external predicate (they are
  top-level conjuncts of preconditions, effects and goals), so that UP checks the symbolic
  plan with the geometry taken as decided by the attachments.
"""

from __future__ import annotations

from tamp.sexpr import Block, recursion_room, to_text

DROPPED_DOMAIN_SECTIONS = frozenset({":modules"})
DECLARATION_SECTIONS = frozenset({":predicates", ":functions"})


def up_readable_text(block: Block | list, external: frozenset[str] = frozenset()) -> str:
    """The domain or problem ``block`` (from ``tamp.sexpr.parse_file``) as UP-readable PDDL.

    ``external`` names the predicates that attachments decide; their atoms are left out.
    """
    cleaned: list = []
    for part in block:
        if _is_section(part, DROPPED_DOMAIN_SECTIONS):
            continue
        if _is_section(part, DECLARATION_SECTIONS):
            part = [part[0], *(_distinct_parameters(item) for item in part[1:])]
        if external:
            with recursion_room():  # blocks may nest MAX_NESTING deep, past Python's default limit
                part = _without_atoms(part, external)
        cleaned.append(part)
    return to_text(cleaned) + "\n"


def _without_atoms(item: object, external: frozenset[str]) -> object:
    """``item`` with every block headed by an external predicate removed (declarations too)."""
    if not isinstance(item, list):
        return item
    kept = [_without_atoms(part, external) for part in item
            if not (isinstance(part, list) and part and isinstance(part[0], str) and part[0] in external)]
    if kept and kept[0] == "and" and len(kept) == 1:
        return []  # an empty conjunction: "()" is PDDL's empty precondition or effect
    return kept


def _is_section(part: object, names: frozenset[str]) -> bool:
    return isinstance(part, list) and bool(part) and isinstance(part[0], str) and part[0] in names


def _distinct_parameters(declaration: object) -> object:
    """``(in ?obj ?obj - thing)`` -> ``(in ?obj ?obj2 - thing)``; anything else unchanged."""
    if not isinstance(declaration, list):
        return declaration  # e.g. the '-' 'number' after a function declaration
    seen: set[str] = {str(word) for word in declaration if isinstance(word, str) and word.startswith("?")}
    used: set[str] = set()
    renamed: list = []
    for word in declaration:
        if isinstance(word, str) and word.startswith("?"):
            name = str(word)
            if name in used:
                number = 2
                while f"{name}{number}" in seen or f"{name}{number}" in used:
                    number += 1
                name = f"{name}{number}"
            used.add(name)
            renamed.append(name)
        else:
            renamed.append(word)
    return renamed
