"""Located PDDL lists -> a Fast Downward ``pddl.Task``, with errors that name file, line and column.

The Fast Downward translator's parser (PyPI ``fast-downward-translate``) is fast and checks
undefined predicates, objects, types and arities.  We hand it our located lists and give it
a ``Context`` whose errors remember the offending item, so its messages can point at the
place in the file.  Requirements are checked here, before it runs.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import itertools
import re
import sys

from fast_downward.translate import options, pddl
from fast_downward.translate.pddl_parser import parsing_functions
from fast_downward.translate.pddl_parser.parse_error import ParseError

from tamp.sexpr import Block, Check, InputError, Location, Word, location_of, open_at_end_warning, recursion_room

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
    check: Check | None = None
    _calls: int = 0

    def layer(self, message: str) -> "_Layer":
        """Fast Downward enters a layer per element (per fact of ``:init``): a cheap one here,
        which also checks the time limit every 1024 layers."""
        self._calls += 1
        if self.check is not None and not self._calls % 1024:
            self.check()
        return _Layer(self._traceback, message)


class _Layer:
    """``Context.layer`` without a generator.  As there, a layer left by an exception stays on
    the trail, so that the trail still says where the error was."""

    __slots__ = ("trail", "message")

    def __init__(self, trail: list[str], message: str) -> None:
        self.trail = trail
        self.message = message

    def __enter__(self) -> None:
        self.trail.append(self.message)

    def __exit__(self, kind, value, traceback) -> bool:
        if kind is None:
            self.trail.pop()
        return False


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
        if not isinstance(word, str):
            raise InputError("expected a requirement such as :strips, found a block", location_of(word))
        if word in SUPPORTED_REQUIREMENTS:
            continue
        what = UNSUPPORTED_REQUIREMENTS.get(str(word))
        if what is not None:
            raise InputError(f"unsupported requirement {word} ({what}): this planner handles "
                             f"classical PDDL with ADL conditions and action costs", location_of(word))
        raise InputError(f"unknown requirement {word}", location_of(word))


def parse_task(domain: Block, problem: Block, check: Check | None = None) -> pddl.Task:
    """Parse both files; raise ``InputError`` with a location on any mistake.

    ``check`` (if given) is called now and then and raises once the time limit has passed.
    """
    with recursion_room():
        return _parse_task(domain, problem, check)


# The translator's defaults, ``_translator_defaults()``, written out: building its argument
# parser costs 5 to 15 ms of a small run (it imports shutil, and argparse looks up the
# translation of every help text).  tests/test_grounding.py checks that they are the
# translator's; an option missing here (a newer translator's) is looked up in its parser.
TRANSLATOR_DEFAULTS = {
    "domain": "domain.pddl", "problem": "problem.pddl", "generate_relaxed_task": False,
    "use_partial_encoding": True, "invariant_generation_max_candidates": 100000, "sas_file": "output.sas",
    "invariant_generation_max_time": 300, "add_implied_preconditions": False, "filter_unreachable_facts": True,
    "reorder_variables": True, "filter_unimportant_vars": True, "keep_no_ops": False, "dump_task": False,
    "layer_strategy": "min", "condition_normalization_strategy": "dnf",
}


class _TranslatorOptions(argparse.Namespace):
    """``TRANSLATOR_DEFAULTS``; an attribute they lack comes from the translator's own parser."""

    def __getattr__(self, name: str) -> object:
        if name.startswith("__"):  # copy, pickle and the like probe for special methods
            raise AttributeError(name)
        return getattr(_translator_defaults(), name)


def use_translator_options(keep_no_ops: bool) -> None:
    """Set the translator's options (a module global it reads) to its defaults, with or
    without ``--keep-no-ops``."""
    chosen = _TranslatorOptions(**TRANSLATOR_DEFAULTS)
    chosen.keep_no_ops = keep_no_ops
    options.options = chosen


@functools.cache
def _translator_defaults() -> argparse.Namespace:
    """The defaults as the translator's argument parser gives them (slow: see ``TRANSLATOR_DEFAULTS``)."""
    return options.parse_args(["domain.pddl", "problem.pddl"])


def _parse_task(domain: Block, problem: Block, check: Check | None) -> pddl.Task:
    check_requirements(domain)
    check_requirements(problem)
    check_supported(domain, problem)
    declared = check_declarations(domain, problem)
    notes = [note for note in (open_at_end_warning(domain), open_at_end_warning(problem)) if note]
    problem, dropped = without_unknown_init_atoms(problem, declared)
    notes.extend(dropped)
    # Fast Downward's parser reads its global options for an action without effects; in a
    # fresh process none are set yet and it raises RuntimeError.  Keep such actions here:
    # grounding sets its own options and drops no-ops unless asked to keep them.
    use_translator_options(keep_no_ops=True)
    context = LocatingContext()
    context.check = check
    # The translator prints warnings to stderr as it goes; they are shown only if the files
    # load, so that a mistake is reported by its one message.
    warnings = io.StringIO()
    with contextlib.redirect_stderr(warnings):
        task = _translator_task(domain, problem, context)
    for note in notes:
        sys.stderr.write(note + "\n")
    if warnings.getvalue():
        sys.stderr.write(warnings.getvalue())
    return task


def _translator_task(domain: Block, problem: Block, context: LocatingContext) -> pddl.Task:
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
    except PARSER_CRASHES as error:
        # The translator's parser assumes a shape it does not check in places (a block where a
        # word belongs, say): on our input that is a malformed file, so it is reported as one.
        layers = list(context._traceback)
        part = _part_of_file(layers) or "here"
        where = location_of(_block_of_layers(context.block, layers)) or context.where
        raise InputError(f"malformed PDDL {part}: the translator's parser cannot read it "
                         f"({type(error).__name__}: {error})", where) from None
    _check_declared_types(domain, problem, type_dict)
    _check_declared_functions(domain, problem, {function.name for function in functions})
    if domain_name != problem_domain_name:
        raise InputError(f"the problem is for domain '{problem_domain_name}' but the domain file "
                         f"defines '{domain_name}'", _name_location(problem, ":domain"))
    if axioms:
        raise InputError("derived predicates (:derived) are not supported", location_of(_section(domain, ":derived")))
    requirements = pddl.Requirements(sorted(set(domain_requirements.requirements + problem_requirements.requirements)))
    all_objects = constants + objects
    init += [pddl.Atom("=", (obj.name, obj.name)) for obj in all_objects]
    return pddl.Task(domain_name, problem_name, requirements, types, all_objects, predicates,
                     functions, init, goal, actions, axioms, use_metric)


PARSER_CRASHES = (TypeError, ValueError, IndexError, KeyError, AttributeError, AssertionError, StopIteration)

CLASSICAL = "this planner handles classical PDDL with ADL conditions and action costs"


def check_supported(domain: Block, problem: Block) -> None:
    """Reject, at their place, the constructs of PDDL versions after 2.1 that we do not plan with.

    Their requirement flags are rejected by ``check_requirements``, but files often use the
    construct without declaring it, and Fast Downward then reports something unrelated
    ("undefined predicate 'preference'", "After the goal nothing is allowed").
    """
    for part in itertools.chain(domain, problem):
        if not isinstance(part, list) or not part:
            continue
        head = part[0]
        if head == ":durative-action":
            name = f" '{part[1]}'" if len(part) > 1 and isinstance(part[1], str) else ""
            raise InputError(f"durative actions are not supported (:durative-action{name}): {CLASSICAL}",
                             location_of(part))
        if head == ":constraints":
            raise InputError(f"trajectory constraints (:constraints) are not supported: {CLASSICAL}",
                             location_of(part))
        if head == ":derived":
            raise InputError(f"derived predicates (:derived) are not supported: {CLASSICAL}", location_of(part))
        if head in (":action", ":goal"):
            preference = _find_head(part, "preference")
            if preference is not None:
                raise InputError(f"preferences (preference ...) are not supported: {CLASSICAL}",
                                 location_of(preference))
            nameless = _find_nameless(part)
            if nameless is not None:
                raise InputError("expected a logical operator or predicate name, found a block (one '(' too many?)",
                                 location_of(nameless))
        if head == ":init":
            for fact in part[1:]:
                if (isinstance(fact, list) and len(fact) == 3 and fact[0] == "at"
                        and isinstance(fact[1], str) and _is_number(fact[1]) and isinstance(fact[2], list)):
                    raise InputError(f"timed initial literals (at {fact[1]} ...) are not supported: {CLASSICAL}",
                                     location_of(fact))


def _find_head(item: list, head: str) -> list | None:
    """The first block inside ``item`` that starts with the word ``head`` (without recursion)."""
    pending = [item]
    while pending:
        current = pending.pop()
        if current and current[0] == head:
            return current
        pending.extend(part for part in reversed(current) if isinstance(part, list))
    return None


def _find_nameless(item: list) -> list | None:
    """The first block inside ``item`` whose first element is itself a block, as in ``((p ?x))``.

    No formula starts so, but a parameter list may: ``(forall ((?x)) ...)`` is caught by
    the parser, and ``:parameters ()`` lists are skipped here.
    """
    pending = [item]
    while pending:
        current = pending.pop()
        if current and isinstance(current[0], list):
            return current[0]
        parts = [part for position, part in enumerate(current) if isinstance(part, list)
                 and not (position > 0 and current[position - 1] == ":parameters")]
        pending.extend(reversed(parts))
    return None


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def check_declarations(domain: Block, problem: Block) -> set[str]:
    """Names declared twice, which Fast Downward accepts without a word.

    It keeps the last of two declarations, so that a later, correct use is the one blamed
    ("wrong number of arguments" for the first signature).  An exact repetition of a type
    or predicate declaration means the same thing and is accepted; two different ones, two
    actions of one name, an object declared twice and a parameter or quantified variable
    listed twice are errors, reported at the second declaration.
    """
    _check_types(_sections(domain, ":types"))
    predicates: dict[str, tuple[list, Location | None, str]] = {}  # name -> (types, where, as written)
    for section in _sections(domain, ":predicates"):
        for entry in section[1:]:
            if not (isinstance(entry, list) and entry and isinstance(entry[0], str)):
                continue  # Fast Downward reports the malformed entry
            name = entry[0]
            signature = [_type_text(kind) for _, kind in _typed_names(entry[1:])]
            previous = predicates.get(name)
            if previous is None:
                predicates[name] = signature, location_of(entry), _type_text(entry)
            elif previous[0] != signature:
                raise InputError(f"predicate '{name}' is declared twice, with different parameters: "
                                 f"{previous[2]}{_first_at(previous[1], entry)} and {_type_text(entry)}",
                                 location_of(entry))
    actions: dict[str, Location | None] = {}
    for part in domain:
        if isinstance(part, list) and len(part) > 1 and part[0] == ":action" and isinstance(part[1], str):
            if part[1] in actions:
                raise InputError(f"action '{part[1]}' is defined twice{_first_at(actions[part[1]], part[1])}",
                                 location_of(part[1]))
            actions[part[1]] = location_of(part[1])
            _check_variables(part, f"action '{part[1]}'")
    for goal in _sections(problem, ":goal"):
        _check_variables(goal, "the goal")
    objects: dict[str, tuple[str, Location | None]] = {}
    for block, section in ((domain, ":constants"), (problem, ":objects")):
        for part in _sections(block, section):
            for name, kind in _typed_names(part[1:]):
                if not isinstance(name, str):
                    continue
                kind_text = _type_text(kind)
                previous = objects.get(name)
                if previous is None:
                    objects[name] = kind_text, location_of(name)
                    continue
                first = _first_at(previous[1], name)
                if previous[0] != kind_text:
                    raise InputError(f"object '{name}' is declared twice, as {previous[0]}{first} and as "
                                     f"{kind_text}", location_of(name))
                raise InputError(f"object '{name}' is declared twice{first}", location_of(name))
    return set(objects)


def without_unknown_init_atoms(problem: Block, objects: set[str]) -> tuple[Block, list[str]]:
    """The problem without initial atoms over objects it never declares, and a warning for each.

    Such an atom can make nothing true or false that the task can use, so it is dropped
    rather than refused: published benchmark files have them (the RA-L 2018 TAMP benchmarks'
    blocksworld C says ``(clear d)`` with no object d).  Goals and actions that name an
    undeclared object stay errors.
    """
    notes: list[str] = []
    copy: Block | None = None
    for position, part in enumerate(problem):
        if not (isinstance(part, list) and part and part[0] == ":init"):
            continue
        kept = type(part)(part.where) if isinstance(part, Block) else []
        for atom in part:
            unknown = _unknown_argument(atom, objects)
            if unknown is None:
                kept.append(atom)
                continue
            where = location_of(unknown)
            at = (f"{where.file}:{where.line}:{where.column}: " if where is not None else
                  f"{problem.where.file}: " if problem.where is not None else "")
            notes.append(f"warning: {at}the initial atom {_type_text(atom)} names the undefined object "
                         f"'{unknown}' (not in :objects or :constants); it is ignored")
        if len(kept) != len(part):
            if copy is None:
                copy = Block(problem.where)
                copy.extend(problem)
                copy.open_at_end = problem.open_at_end
            copy[position] = kept
    return (problem if copy is None else copy), notes


def _unknown_argument(atom: object, objects: set[str]) -> str | None:
    """The first argument of a plain initial atom (not a function value) that is not a declared object."""
    if not (isinstance(atom, list) and atom and isinstance(atom[0], str)) or atom[0] in (":init", "=", "not", "at"):
        return None
    for argument in atom[1:]:
        if isinstance(argument, str) and argument not in objects:
            return argument
    return None


def _check_types(sections: list[list]) -> None:
    """A type with two different parents, or one that is its own ancestor."""
    parents: dict[str, tuple[str, Location | None, object]] = {}  # type -> (parent, where, the name as written)
    for section in sections:
        for name, parent in _typed_names(section[1:]):
            if not isinstance(name, str):
                continue
            parent_text = _type_text(parent)
            previous = parents.get(name)
            if previous is None:
                parents[name] = parent_text, location_of(name), name
            elif previous[0] != parent_text:
                raise InputError(f"type '{name}' is declared twice, with parent '{previous[0]}'"
                                 f"{_first_at(previous[1], name)} and with parent '{parent_text}'",
                                 location_of(name))
    for start in parents:
        chain = [start]
        while chain[-1] in parents and parents[chain[-1]][0] != "object":
            parent = parents[chain[-1]][0]
            if parent in chain:
                cycle = " - ".join(chain[chain.index(parent):] + [parent])
                raise InputError(f"type '{parent}' is its own ancestor ({cycle})", parents[parent][1])
            chain.append(parent)


def _check_variables(item: list, owner: str) -> None:
    """No parameter list or quantifier lists one variable twice (Fast Downward keeps one)."""
    lists: list[tuple[list, str]] = []
    for index, part in enumerate(item[:-1]):
        if part == ":parameters" and isinstance(item[index + 1], list):
            lists.append((item[index + 1], f"the parameters of {owner}"))
    pending = [part for part in item if isinstance(part, list)]
    while pending:
        current = pending.pop()
        if current and current[0] in ("forall", "exists") and len(current) > 1 and isinstance(current[1], list):
            lists.append((current[1], f"a {current[0]} in {owner}"))
        pending.extend(part for part in current if isinstance(part, list))
    for variables, where in lists:
        seen: dict[str, object] = {}
        for name, _ in _typed_names(variables):
            if not isinstance(name, str):
                continue
            if name in seen:
                raise InputError(f"variable '{name}' is listed twice in {where}{_first_at(location_of(seen[name]), name)}",
                                 location_of(name))
            seen[name] = name


def _typed_names(items: list) -> list[tuple[object, object]]:
    """The (name, type) pairs of a typed list ``a b - t c``; a name without a type is an 'object'.

    A malformed list (a '-' at the end) gives what can be read; Fast Downward reports the rest.
    """
    pairs: list[tuple[object, object]] = []
    pending: list[object] = []
    position = 0
    while position < len(items):
        item = items[position]
        if isinstance(item, str) and item == "-" and position + 1 < len(items):
            pairs.extend((name, items[position + 1]) for name in pending)
            pending = []
            position += 2
        else:
            pending.append(item)
            position += 1
    pairs.extend((name, "object") for name in pending)
    return pairs


def _type_text(kind: object) -> str:
    if isinstance(kind, list):
        return "(" + " ".join(_type_text(part) for part in kind) + ")"
    return str(kind)


def _first_at(first: Location | None, here: object) -> str:
    """Where the first declaration was, as " (first at 3:12)"; with its file when that is another one."""
    if first is None:
        return ""
    where = location_of(here)
    if where is not None and where.file == first.file:
        return f" (first at {first.line}:{first.column})"
    return f" (first at {first})"


def _sections(block: Block, name: str) -> list[list]:
    return [part for part in block if isinstance(part, list) and part and part[0] == name]


def expand_either(domain: Block) -> Block:
    """A copy of ``domain`` (or of a problem) in which no action or quantifier variable has an ``(either ...)`` type.

    Fast Downward's parser accepts ``either`` only in predicate declarations, but PDDL also
    allows it for action parameters and quantified variables.  An action is copied once per
    choice of alternatives (the copies keep its name, so ground actions are named as
    written); ``(forall (?x - (either a b)) F)`` becomes the conjunction of a ``forall`` over
    ``a`` and one over ``b``, and ``exists`` the disjunction.  Words keep their positions.
    Sections without formulas (``:init`` above all, which may hold millions of facts) are
    kept as they are, not copied.
    """
    parts: list = []
    for part in domain:
        if isinstance(part, list) and part and part[0] == ":action":
            parts.extend(_expand_action(part))
        elif isinstance(part, list) and part and isinstance(part[0], str) and part[0] in NO_FORMULAS:
            parts.append(part)
        else:
            parts.append(_expand_quantifiers(part))
    return _block(domain.where, parts)


NO_FORMULAS = frozenset({"domain", "problem", ":domain", ":requirements", ":types", ":constants",
                         ":predicates", ":functions", ":objects", ":init"})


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


def _expand_action(action: list) -> list[Block]:
    body = [_expand_quantifiers(part) for part in action]
    where = getattr(action, "where", None)
    if ":parameters" not in body:
        return [_block(where, body)]
    position = body.index(":parameters") + 1
    alternatives = _either_alternatives(body[position]) if position < len(body) and isinstance(
        body[position], list) else None
    if alternatives is None:
        return [_block(where, body)]
    return [_block(where, body[:position] + [parameters] + body[position + 1:])
            for parameters in alternatives]


def _expand_quantifiers(item: object) -> object:
    if not isinstance(item, list):
        return item
    parts = [_expand_quantifiers(part) for part in item]
    head = parts[0] if parts else None
    if head in ("forall", "exists") and len(parts) == 3 and isinstance(parts[1], list):
        alternatives = _either_alternatives(parts[1])
        if alternatives is not None:
            junctor = "and" if head == "forall" else "or"
            if isinstance(head, Word):
                junctor = Word(junctor, head.where)
            where = getattr(item, "where", None)
            return _block(where, [junctor] + [_block(where, [head, variables, parts[2]])
                                              for variables in alternatives])
    return _block(getattr(item, "where", None), parts)


def _name_location(block: Block, section: str) -> Location | None:
    found = _section(block, section)
    return location_of(found) if found is not None else block.where


def _check_declared_functions(domain: Block, problem: Block, declared: set[str]) -> None:
    """Fast Downward silently makes an action unreachable whose cost uses an undeclared function."""
    known = declared | {"total-cost"}

    def check(item: object, numeric: bool) -> None:
        if not isinstance(item, list) or not item:
            return
        if numeric and isinstance(item[0], str):
            if item[0] not in known:
                raise InputError(f"undefined function '{item[0]}': it is not declared in :functions",
                                 location_of(item[0]))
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
                    if isinstance(name, str) and name not in known:
                        raise InputError(f"undefined type '{name}'", location_of(name))

    def walk(block: list) -> None:
        for index, part in enumerate(block):
            if not isinstance(part, list) or not part or part[0] == ":init":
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
