"""Located PDDL lists -> a Fast Downward ``pddl.Task``, with errors that name file, line and column.

The Fast Downward translator's parser (PyPI ``fast-downward-translate``) is fast and checks
undefined predicates, objects, types and arities.  We hand it our located lists and give it
a ``Context`` whose errors remember the offending item, so its messages can point at the
place in the file.  Requirements are checked here, before it runs.
"""

from __future__ import annotations

import itertools
import re

from fast_downward.translate import options, pddl
from fast_downward.translate.pddl_parser import parsing_functions
from fast_downward.translate.pddl_parser.parse_error import ParseError

from tamp.sexpr import Block, InputError, Location, Word, location_of

SUPPORTED_REQUIREMENTS = frozenset({
    ":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions",
    ":equality", ":existential-preconditions", ":universal-preconditions",
    ":quantified-preconditions", ":conditional-effects", ":adl", ":action-costs",
})

UNSUPPORTED_REQUIREMENTS = {
    ":numeric-fluents": "numeric fluents", ":fluents": "numeric fluents",
    ":object-fluents": "object fluents", ":durative-actions": "durative actions",
    ":duration-inequalities": "durative actions", ":continuous-effects": "continuous effects",
    ":timed-initial-literals": "timed initial literals", ":derived-predicates": "derived predicates",
    ":preferences": "preferences", ":constraints": "trajectory constraints",
}


class LocatedParseError(Exception):
    def __init__(self, message: str, where: Location | None) -> None:
        super().__init__(message)
        self.message = message
        self.where = where


class LocatingContext(parsing_functions.Context):
    """Fast Downward's parse context, but its errors carry the offending item's position.

    Fast Downward words its messages for its own developers ("Expected logical operator
    or predicate name") and follows them with a trail of every parsing layer.  A user
    needs what is wrong and where: the message is reworded (``_reworded``) and the trail
    shortened to the part of the file it is in, e.g. "in the precondition of action 'move'".
    """

    def error(self, message, item=None, syntax=None):  # noqa: D102 - same contract as the parent
        headline, explanation = _reworded(message, item)
        where_in_file = _part_of_file(list(self._traceback))
        text = f"{headline} {where_in_file}" if where_in_file else headline
        if explanation:
            text = f"{text}: {explanation}"
        if syntax is not None:
            text = f"{text} (expected {syntax})"
        where = location_of(item)
        if where is None and self.block is not None:  # no item: the part of the file it is in
            where = location_of(_block_of_layers(self.block, list(self._traceback)))
        raise LocatedParseError(text, where or self.where)

    where: Location | None = None
    block: Block | None = None  # the file being parsed


ARITY_MESSAGE = re.compile(r"Predicate '(?P<name>.+)' of arity (?P<arity>\d+) used with (?P<given>\d+) arguments")


def _reworded(message: str, item: object) -> tuple[str, str]:
    """Fast Downward's message about ``item`` in the words a PDDL author would use: (what, why)."""
    message = message.strip().rstrip(".")
    word = item if item is not None and not isinstance(item, list) else None
    arity = ARITY_MESSAGE.fullmatch(message)
    if arity is not None:
        return (f"wrong number of arguments for predicate '{arity['name']}'",
                f"it takes {arity['arity']}, {arity['given']} given")
    if word is None:
        return message, ""
    if word in NUMERIC_WORDS and message in ("Expected logical operator or predicate name", "Undefined predicate"):
        return (f"'{word}' is not supported",
                "numeric conditions and effects other than (increase (total-cost) ...) need numeric fluents")
    if message == "Expected logical operator or predicate name":
        return f"undefined predicate '{word}'", "it is neither declared in :predicates nor a logical operator"
    if message in ("Undefined predicate", "Undeclared predicate"):
        return f"undefined predicate '{word}'", "it is not declared in :predicates"
    if message == "Undefined object":
        return f"undefined object '{word}'", "it is not in :objects or :constants"
    if message == "Undefined variable":
        return f"undefined variable '{word}'", "it is not a parameter or quantified variable there"
    return f"{message}: {word}", ""


NUMERIC_WORDS = frozenset({">", "<", ">=", "<=", "assign", "decrease", "scale-up", "scale-down"})


def _block_of_layers(block: Block, layers: list[str]) -> object:
    """The block of ``block`` (a parsed file) that Fast Downward's innermost known layer names."""
    action = next((layer[len("Parsing action '"):-1] for layer in layers
                   if layer.startswith("Parsing action '")), None)
    if action is not None:
        return next((part for part in block if isinstance(part, list) and len(part) > 1
                     and part[0] == ":action" and part[1] == action), None)
    element = next((layer for layer in layers if layer.endswith("in init block")), None)
    init = _section(block, ":init")
    if element is not None and init is not None:
        number = int(element.split("#")[1].split()[0])
        return init[number] if number < len(init) else init
    for layer, section in (("Parsing goal", ":goal"), ("Parsing metric", ":metric"),
                           ("Parsing objects", ":objects"), ("Parsing types", ":types"),
                           ("Parsing predicates", ":predicates"), ("Parsing functions", ":functions")):
        if layer in layers:
            return _section(block, section)
    return None


def _part_of_file(layers: list[str]) -> str:
    """Fast Downward's parsing layers -> "in the effect of action 'move'" (or "" if unknown)."""
    action = next((layer[len("Parsing action '"):-1] for layer in layers
                   if layer.startswith("Parsing action '")), None)
    parts = {"Parsing parameters": "parameters", "Parsing precondition": "precondition",
             "Parsing effect": "effect", "Parsing goal": "goal", "Parsing objects": ":objects",
             "Parsing predicates": ":predicates", "Parsing types": ":types",
             "Parsing constants": ":constants", "Parsing functions": ":functions",
             "Parsing requirements": ":requirements", "Parsing metric": ":metric"}
    part = next((parts[layer] for layer in layers if layer in parts), None)
    if part is None and any(layer.endswith("in init block") for layer in layers):
        part = "initial state"
    if action is not None:
        return f"in the {part} of action '{action}'" if part else f"in action '{action}'"
    return f"in the {part}" if part else ""


def _section(block: Block, name: str) -> Block | None:
    for part in block:
        if isinstance(part, list) and part and part[0] == name:
            return part
    return None


def check_requirements(block: Block) -> None:
    section = _section(block, ":requirements")
    if section is None:
        return
    for word in section[1:]:
        if word in SUPPORTED_REQUIREMENTS:
            continue
        what = UNSUPPORTED_REQUIREMENTS.get(str(word))
        if what is not None:
            raise InputError(f"unsupported requirement {word} ({what}): this planner handles "
                             f"classical PDDL with ADL conditions and action costs", location_of(word))
        raise InputError(f"unknown requirement {word}", location_of(word))


def parse_task(domain: Block, problem: Block) -> pddl.Task:
    """Parse both files; raise ``InputError`` with a location on any mistake."""
    check_requirements(domain)
    check_requirements(problem)
    # Fast Downward's parser reads its global options for an action without effects; in a
    # fresh process none are set yet and it raises RuntimeError.  Keep such actions here:
    # grounding sets its own options and drops no-ops unless asked to keep them.
    options.set_options(["domain.pddl", "problem.pddl", "--keep-no-ops"])
    context = LocatingContext()
    try:
        context.where, context.block = domain.where, domain
        (domain_name, domain_requirements, types, type_dict, constants, predicates,
         predicate_dict, functions, actions, axioms) = parsing_functions.parse_domain_pddl(
            context, expand_either(domain))
        context.where, context.block = problem.where, problem
        (problem_name, problem_domain_name, problem_requirements, objects, init, goal,
         use_metric) = parsing_functions.parse_problem_pddl(
            context, expand_either(problem), type_dict, predicate_dict, {c.name for c in constants})
    except LocatedParseError as error:
        raise InputError(error.message, error.where) from None
    except ParseError as error:  # raised without our context (e.g. by a helper that makes its own)
        raise InputError(str(error).strip(), context.where) from None
    _check_declared_types(domain, problem, type_dict)
    _check_declared_functions(domain, problem, {function.name for function in functions})
    if domain_name != problem_domain_name:
        raise InputError(f"the problem is for domain '{problem_domain_name}' but the domain file "
                         f"defines '{domain_name}'", _name_location(problem, ":domain"))
    if axioms:
        raise InputError("derived predicates (:derived) are not supported", location_of(_section(domain, ":derived")))
    requirements = pddl.Requirements(sorted(set(domain_requirements.requirements + problem_requirements.requirements)))
    all_objects = constants + objects
    _check_duplicates(problem, [o.name for o in all_objects])
    init += [pddl.Atom("=", (obj.name, obj.name)) for obj in all_objects]
    return pddl.Task(domain_name, problem_name, requirements, types, all_objects, predicates,
                     functions, init, goal, actions, axioms, use_metric)


def expand_either(domain: Block) -> Block:
    """A copy of ``domain`` (or of a problem) in which no action or quantifier variable has an ``(either ...)`` type.

    Fast Downward's parser accepts ``either`` only in predicate declarations, but PDDL also
    allows it for action parameters and quantified variables.  An action is copied once per
    choice of alternatives (the copies keep its name, so ground actions are named as
    written); ``(forall (?x - (either a b)) F)`` becomes the conjunction of a ``forall`` over
    ``a`` and one over ``b``, and ``exists`` the disjunction.  Words keep their positions.
    """
    parts: list = []
    for part in domain:
        if isinstance(part, list) and part and part[0] == ":action":
            parts.extend(_expand_action(part))
        else:
            parts.append(_expand_quantifiers(part))
    return _block(domain.where, parts)


def _block(where: Location | None, items: list) -> Block:
    block = Block(where)
    block.extend(items)
    return block


def _either_alternatives(typed_list: list) -> list[Block] | None:
    """The typed lists ``typed_list`` stands for, one per choice of each ``either``; None if it has none."""
    choices = [(position, item[1:]) for position, item in enumerate(typed_list)
               if isinstance(item, list) and item and item[0] == "either"
               and position > 0 and typed_list[position - 1] == "-"]
    if not choices:
        return None
    results = []
    for picked in itertools.product(*(alternatives for _, alternatives in choices)):
        copy = list(typed_list)
        for (position, _), kind in zip(choices, picked):
            copy[position] = kind
        results.append(_block(getattr(typed_list, "where", None), copy))
    return results


def _expand_action(action: Block) -> list[Block]:
    body = [_expand_quantifiers(part) for part in action]
    if ":parameters" not in body:
        return [_block(action.where, body)]
    position = body.index(":parameters") + 1
    alternatives = _either_alternatives(body[position]) if position < len(body) and isinstance(
        body[position], list) else None
    if alternatives is None:
        return [_block(action.where, body)]
    return [_block(action.where, body[:position] + [parameters] + body[position + 1:])
            for parameters in alternatives]


def _expand_quantifiers(item: object) -> object:
    if not isinstance(item, list):
        return item
    parts = [_expand_quantifiers(part) for part in item]
    head = parts[0] if parts else None
    if head in ("forall", "exists") and len(parts) == 3 and isinstance(parts[1], list):
        alternatives = _either_alternatives(parts[1])
        if alternatives is not None:
            junctor = Word("and" if head == "forall" else "or", head.where)
            return _block(item.where, [junctor] + [_block(item.where, [head, variables, parts[2]])
                                                   for variables in alternatives])
    return _block(getattr(item, "where", None), parts)


def _name_location(block: Block, section: str) -> Location | None:
    found = _section(block, section)
    return location_of(found) if found is not None else block.where


def _check_duplicates(problem: Block, names: list[str]) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            where = None
            objects = _section(problem, ":objects")
            if objects is not None:
                where = next((w.where for w in objects if isinstance(w, Word) and w == name), None)
            raise InputError(f"object '{name}' is declared twice", where)
        seen.add(name)


def _check_declared_functions(domain: Block, problem: Block, declared: set[str]) -> None:
    """Fast Downward silently makes an action unreachable whose cost uses an undeclared function."""
    known = declared | {"total-cost"}

    def check(item: object, numeric: bool) -> None:
        if not isinstance(item, list) or not item:
            return
        if numeric and isinstance(item[0], Word):
            if item[0] not in known:
                raise InputError(f"undefined function '{item[0]}': it is not declared in :functions", item[0].where)
            return
        head = item[0]
        if head in ("increase", "decrease", "assign", "scale-up", "scale-down") and len(item) == 3:
            check(item[1], True)
            check(item[2], True)
            return
        for part in item:
            check(part, False)

    for part in domain:
        if isinstance(part, list) and part and part[0] == ":action":
            check(part, False)
    init = _section(problem, ":init")
    for fact in (init[1:] if init is not None else []):
        if isinstance(fact, list) and len(fact) == 3 and fact[0] == "=" and isinstance(fact[1], list):
            check(fact[1], True)


def _check_declared_types(domain: Block, problem: Block, type_dict: dict) -> None:
    """Fast Downward accepts objects and parameters of undeclared types; we do not."""
    known = set(type_dict) | {"object"}

    def check_typed_list(items: list) -> None:
        for position, item in enumerate(items):
            if item == "-" and position + 1 < len(items):
                kind = items[position + 1]
                names = kind[1:] if isinstance(kind, list) and kind and kind[0] == "either" else [kind]
                for name in names:
                    if isinstance(name, Word) and name not in known:
                        raise InputError(f"undefined type '{name}'", name.where)

    def walk(block: list) -> None:
        for index, part in enumerate(block):
            if not isinstance(part, list) or not part:
                continue
            if index > 0 and block[index - 1] == ":parameters":
                check_typed_list(part)
            elif part[0] in ("forall", "exists") and len(part) > 1 and isinstance(part[1], list):
                check_typed_list(part[1])
            elif part[0] in (":objects", ":constants"):
                check_typed_list(part[1:])
            elif block[0] in (":predicates", ":functions"):
                check_typed_list(part[1:])
            walk(part)

    walk(domain)
    walk(problem)
