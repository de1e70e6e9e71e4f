"""Binding external predicates to attachments, and taking them out of the symbolic task.

After binding, the Fast Downward task that gets grounded mentions no external predicate:
each action schema instead carries the checker and effect calls to make, with argument
templates that the ground operator's arguments fill in.  Every mistake a user can make in
the declaration is reported here, with its place in the file.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fast_downward.translate import pddl

from tamp.attachment import CHECKER, EFFECT, OBSERVER, Attachment, AttachmentPackage
from tamp.modules import ModuleDeclaration
from tamp.registry import Registry, resolve_python_path
from tamp.sexpr import Block, InputError, Location, Word

KIND_WORD = {CHECKER: "condition checker", EFFECT: "effect applier", OBSERVER: "observer"}
A_KIND = {CHECKER: "a condition checker", EFFECT: "an effect applier", OBSERVER: "an observer"}


@dataclass(frozen=True)
class ExternalCall:
    """An external atom of an action schema: its attachment and where its arguments come from."""

    attachment: Attachment
    predicate: str
    template: tuple[int | str, ...]  # an int is a schema parameter position, a str a constant

    def arguments(self, action_args: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(action_args[t] if isinstance(t, int) else t for t in self.template)


@dataclass
class Bindings:
    checkers: dict[str, list[ExternalCall]] = field(default_factory=dict)
    effects: dict[str, list[ExternalCall]] = field(default_factory=dict)
    goal: list[ExternalCall] = field(default_factory=list)  # checkers of the goal (constant arguments)
    packages: list[AttachmentPackage] = field(default_factory=list)
    attachments: dict[str, Attachment] = field(default_factory=dict)  # by predicate (observers too)
    # Observed fluents: predicate -> (observer, parameter types); they stay in the task.
    observers: dict[str, tuple[Attachment, tuple[str, ...]]] = field(default_factory=dict)


def bind(task: pddl.Task, declarations: list[ModuleDeclaration], registry: Registry,
         domain: Block, problem: Block) -> Bindings:
    """Resolve every declaration and strip external atoms from ``task`` (in place)."""
    predicates = {p.name: p for p in task.predicates}
    bindings = Bindings()
    for declaration in declarations:
        attachment = _resolve(declaration, registry, predicates)
        bindings.attachments[declaration.predicate] = attachment
        if attachment.package is not None and attachment.package not in bindings.packages:
            bindings.packages.append(attachment.package)
    for declaration in declarations:
        attachment = bindings.attachments[declaration.predicate]
        if attachment.kind == OBSERVER:
            bindings.observers[declaration.predicate] = (attachment, declaration.parameter_types)
    external = {name: a for name, a in bindings.attachments.items() if a.kind != OBSERVER}
    for atom in task.init:
        if isinstance(atom, pddl.Atom) and atom.predicate in external:
            raise InputError(f"external predicate '{atom.predicate}' appears in :init; its truth comes "
                             f"from its attachment, never from the initial state",
                             _find_word(problem, ":init", atom.predicate))
    for action in task.actions:
        # Each part is searched on its own, so that a predicate used in both points at the right one.
        where_pre = lambda name, a=action: _find_word(domain, a.name, name, ":precondition")  # noqa: E731
        where = lambda name, a=action: _find_word(domain, a.name, name, ":effect")  # noqa: E731
        parameters = [p.name for p in action.parameters]
        calls, action.precondition = _take_checkers(action.precondition, external, parameters, where_pre,
                                                    f"the precondition of action '{action.name}'")
        if calls:
            bindings.checkers[action.name] = calls
        kept_effects = []
        effect_calls = []
        for effect in action.effects:
            name = effect.literal.predicate
            if name not in external:
                kept_effects.append(effect)
                continue
            attachment = external[name]
            if attachment.kind != EFFECT:
                raise InputError(f"'{name}' is bound to {A_KIND[attachment.kind]} ({attachment.name}) "
                                 f"but appears in the effect of action '{action.name}'; only effect "
                                 f"appliers may appear in effects", where(name))
            if effect.literal.negated or effect.parameters or not isinstance(effect.condition, pddl.Truth):
                raise InputError(f"external effect '{name}' of action '{action.name}' must be a plain "
                                 f"positive atom (not negated, conditional or universal)", where(name))
            effect_calls.append(ExternalCall(attachment, name, _template(effect.literal.args, parameters,
                                                                         where(name))))
        action.effects = kept_effects
        if effect_calls:
            bindings.effects[action.name] = effect_calls
    goal_calls, task.goal = _take_checkers(task.goal, external, [], lambda n: _find_word(problem, ":goal", n),
                                           "the goal")
    bindings.goal = goal_calls
    return bindings


def _resolve(declaration: ModuleDeclaration, registry: Registry, predicates: dict) -> Attachment:
    predicate = predicates.get(declaration.predicate)
    if predicate is None:
        raise InputError(f"external predicate '{declaration.predicate}' is not declared in :predicates",
                         declaration.where)
    declared_types = tuple(str(a.type_name) for a in predicate.arguments)
    if len(declared_types) != len(declaration.parameter_types):
        raise InputError(f"module entry for '{declaration.predicate}' has {len(declaration.parameter_types)} "
                         f"parameters but the predicate has {len(declared_types)}", declaration.where)
    if declared_types != declaration.parameter_types:
        raise InputError(f"module entry for '{declaration.predicate}' has parameter types "
                         f"{' '.join(declaration.parameter_types)} but :predicates declares "
                         f"{' '.join(declared_types)}", declaration.where)
    name = declaration.implementation
    if ":" in name:
        try:
            function, origin = resolve_python_path(name)
        except InputError as error:  # say which module entry named it
            raise InputError(error.message, declaration.where) from error.__cause__
        known = getattr(function, "tamp_attachment", None)
        if isinstance(known, Attachment):
            attachment = known
        else:
            attachment = Attachment(name, declaration.kind, function, None, origin=origin)
    else:
        attachment = registry.find(name.lower())
        if attachment is None:
            registry.load_all(strict=False)
            names = ", ".join(sorted(registry.attachments)) or "none"
            raise InputError(f"unknown attachment '{name}' for '{declaration.predicate}' (registered: {names}; "
                             f"or give a Python path module:callable, or load a file with --attachments)",
                             declaration.where)
    if attachment.kind != declaration.kind:
        raise InputError(f"'{declaration.predicate}' is declared as {A_KIND[declaration.kind]} but "
                         f"{attachment.name} is {A_KIND[attachment.kind]}", declaration.where)
    if attachment.arity is not None and attachment.arity != len(declared_types):
        raise InputError(f"{attachment.name} takes {attachment.arity} arguments but '{declaration.predicate}' "
                         f"has {len(declared_types)}", declaration.where)
    return attachment


def _take_checkers(condition: pddl.Condition, external: dict[str, Attachment], parameters: list[str],
                   where, what: str) -> tuple[list[ExternalCall], pddl.Condition]:
    parts = condition.parts if isinstance(condition, pddl.Conjunction) else [condition]
    calls: list[ExternalCall] = []
    kept = []
    for part in parts:
        if isinstance(part, pddl.Literal) and part.predicate in external:
            attachment = external[part.predicate]
            if attachment.kind != CHECKER:
                raise InputError(f"'{part.predicate}' is bound to an effect applier ({attachment.name}) but "
                                 f"appears in {what}; only condition checkers may appear there",
                                 where(part.predicate))
            if part.negated:
                raise InputError(f"external predicate '{part.predicate}' is negated in {what}; checkers "
                                 f"decide positive atoms only", where(part.predicate))
            calls.append(ExternalCall(attachment, part.predicate,
                                      _template(part.args, parameters, where(part.predicate))))
        else:
            _reject_nested(part, external, where, what)
            kept.append(part)
    if not calls:
        return [], condition
    return calls, pddl.Conjunction(kept).simplified() if kept else pddl.Truth()


def _reject_nested(condition: pddl.Condition, external: dict, where, what: str) -> None:
    if isinstance(condition, pddl.Literal):
        return
    for part in condition.parts:
        if isinstance(part, pddl.Literal) and part.predicate in external:
            raise InputError(f"external predicate '{part.predicate}' must be a top-level conjunct of {what} "
                             f"(not inside or/not/forall/exists/imply)", where(part.predicate))
        _reject_nested(part, external, where, what)


def _template(args, parameters: list[str], where: Location | None) -> tuple[int | str, ...]:
    template: list[int | str] = []
    for arg in args:
        if arg.startswith("?"):
            if arg not in parameters:
                raise InputError(f"external atoms may use only action parameters and constants, not {arg}", where)
            template.append(parameters.index(arg))
        else:
            template.append(str(arg))
    return tuple(template)


def _find_word(block: Block, section: str, word: str, part: str | None = None) -> Location | None:
    """The first occurrence of ``word`` inside the block that starts with ``section`` (or its name).

    With ``part`` (e.g. ``":effect"``) only the item after that keyword of an action is searched;
    when it holds no such word, the whole action is.
    """
    def search(item: object, inside: bool) -> Location | None:
        if isinstance(item, Word):
            return item.where if inside and item == word else None
        if not isinstance(item, list):
            return None
        is_action = len(item) > 1 and item[0] == ":action" and item[1] == section
        if is_action and part is not None and part in item[:-1]:
            found = search(item[item.index(part) + 1], True)
            if found is not None:
                return found
        here = inside or (len(item) > 0 and item[0] == section) or is_action
        for element in item:
            found = search(element, here)
            if found is not None:
                return found
        return None
    return search(block, False)
