"""Check a plan with unified-planning's validator, independently of our own grounding.

The point of validating is a second opinion: our planner grounds with Fast Downward's
translator, so the check must not.  unified-planning reads the files with its own parser
(after ``tamp.pddl_cleanup`` smooths over the IPC quirks its grammar rejects) and replays
the plan with its own simulator.

unified-planning is imported inside the functions: importing it costs ~0.7 s and
``tamp solve`` without ``--validate`` must not pay that.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tamp.attachment import OBSERVER
from tamp.pddl_cleanup import up_readable_text
from tamp.sexpr import Block, InputError, parse_file

if TYPE_CHECKING:
    from unified_planning.model import Problem
    from unified_planning.plans import SequentialPlan


@dataclass(frozen=True)
class Verdict:
    valid: bool
    reason: str
    cost: float | None = None  # plan cost by the problem's metric (plan length without one), if valid
    checked: bool = True  # False when unified-planning could not read the task, so nothing was checked


def validate_plan(domain_path: str | Path, problem_path: str | Path,
                  plan: list[tuple[str, ...]], observed: "Observed | None" = None) -> Verdict:
    """Replay ``plan`` (steps ``("action", "arg", ...)``, any case) in unified-planning.

    ``observed`` (predicate -> argument tuples) replaces the problem's initial atoms of
    observed fluents (``tamp.observation``): the plan starts where the planner saw the
    objects, and the warnings said so.  Raises ``tamp.sexpr.InputError`` when the files
    cannot be read at all; a task that unified-planning itself rejects gives an invalid
    verdict saying so, since then the plan could not be checked.
    """
    try:
        problem = read_up_problem(domain_path, problem_path, observed)
    except InputError:
        raise
    except Exception as error:  # UP's parser raises many types (SyntaxError, UPException, ...)
        return Verdict(False, f"unified-planning cannot read the task: {type(error).__name__}: {error}",
                       checked=False)
    mapped = to_up_plan(problem, plan)
    if isinstance(mapped, str):
        return Verdict(False, mapped)
    return _replay(problem, mapped)


Observed = dict[str, frozenset[tuple[str, ...]]]


def read_up_problem(domain_path: str | Path, problem_path: str | Path, observed: Observed | None = None) -> "Problem":
    """The task as a UP ``Problem`` (in UP's global environment, see ``_read_cached``).

    Cached per file version, because ``tamp compare`` validates several planners' plans
    for the same problem and UP's parser needs seconds on the larger ones.
    """
    frozen = None if observed is None else tuple(sorted((p, tuple(sorted(a))) for p, a in observed.items()))
    return _read_cached(_file_key(domain_path), _file_key(problem_path), frozen)


def _file_key(path: str | Path) -> tuple[str, int, int]:
    resolved = Path(path).resolve()
    try:
        status = resolved.stat()
    except OSError:
        return str(resolved), 0, 0  # parse_file reports the missing file as an InputError
    return str(resolved), status.st_mtime_ns, status.st_size


@functools.lru_cache(maxsize=8)
def _read_cached(domain_key: tuple[str, int, int], problem_key: tuple[str, int, int],
                 observed: tuple[tuple[str, tuple[tuple[str, ...], ...]], ...] | None = None) -> "Problem":
    """Read in UP's global environment, allowing one name for different kinds of element.

    IPC domains often name a type and a predicate alike (``(truck ?t - truck)``); UP's
    default flag rejects that, PDDL does not.  The flag is only consulted while names are
    added, so it is lowered for the reading alone and then restored.  A private
    environment would be cleaner, but UP 1.3's validator grounds actions in the global
    environment whatever the problem's (``create_action_with_given_subs``) and then fails.
    """
    from unified_planning.environment import get_environment
    from unified_planning.io import PDDLReader

    from tamp.modules import split_modules

    domain_block = parse_file(domain_key[0])
    external = frozenset(declaration.predicate for declaration in split_modules(domain_block)[1]
                         if declaration.kind != OBSERVER)
    domain_text = up_readable_text(domain_block, external)
    problem_block = parse_file(problem_key[0])
    if observed:
        problem_block = with_initial_atoms(problem_block, dict(observed))
    problem_text = up_readable_text(problem_block, external)
    environment = get_environment()
    strict = environment.error_used_name
    environment.error_used_name = False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the "name already defined" warnings
            return PDDLReader(environment=environment).parse_problem_string(domain_text, problem_text)
    finally:
        environment.error_used_name = strict


def with_initial_atoms(problem: Block, observed: dict[str, tuple[tuple[str, ...], ...]]) -> Block:
    """The problem with the :init atoms of each observed predicate replaced by ``observed``'s."""
    changed = Block(problem.where)
    for part in problem:
        if isinstance(part, list) and part and part[0] == ":init":
            kept = [atom for atom in part[1:] if not (isinstance(atom, list) and atom and atom[0] in observed)]
            part = [part[0], *kept, *([predicate, *args] for predicate, tuples in sorted(observed.items())
                                      for args in tuples)]
        changed.append(part)
    return changed


def to_up_plan(problem: "Problem", plan: list[tuple[str, ...]]) -> "SequentialPlan | str":
    """Plan steps -> a UP ``SequentialPlan``, or a message naming the first step that does not fit.

    UP's reader lower-cases every name and keeps it otherwise, so a step maps by its
    lower-cased name; plans from other planners may be upper-case.
    """
    from unified_planning.exceptions import UPTypeError, UPValueError
    from unified_planning.plans import ActionInstance, SequentialPlan

    instances = []
    for number, step in enumerate(plan, start=1):
        if not step:
            return f"step {number} is empty"
        name, *arguments = (str(word).lower() for word in step)
        text = "(" + " ".join(step) + ")"
        if not problem.has_action(name):
            return f"step {number} {text}: no action named '{name}'"
        action = problem.action(name)
        if len(arguments) != len(action.parameters):
            return (f"step {number} {text}: action '{name}' takes {len(action.parameters)} "
                    f"argument(s), the plan gives {len(arguments)}")
        objects = []
        for argument in arguments:
            if not problem.has_object(argument):
                return f"step {number} {text}: no object named '{argument}'"
            objects.append(problem.object(argument))
        try:
            instances.append(ActionInstance(action, objects))
        except (UPTypeError, UPValueError) as error:
            return f"step {number} {text}: {error}"
    return SequentialPlan(instances, environment=problem.environment)


def _replay(problem: "Problem", plan: "SequentialPlan") -> Verdict:
    from unified_planning.engines import SequentialPlanValidator, ValidationResultStatus
    from unified_planning.exceptions import UPException

    validator = SequentialPlanValidator(environment=problem.environment)
    validator.skip_checks = _only_undefined_numbers_in_the_way(problem, validator)
    try:
        result = validator.validate(problem, plan)
    except UPException as error:  # e.g. a step whose cost is a value the initial state leaves undefined
        return Verdict(False, _shortened(f"unified-planning cannot replay the plan: {type(error).__name__}: {error}"))
    if result.status != ValidationResultStatus.VALID:
        messages = "; ".join(log.message for log in result.log_messages) or str(result.reason)
        return Verdict(False, _shortened(messages))
    cost = _cost(result.metric_evaluations, len(plan.actions))
    return Verdict(True, f"valid: the {len(plan.actions)} step(s) reach the goal", cost)


def _only_undefined_numbers_in_the_way(problem: "Problem", validator: Any) -> bool:
    """Whether UP refuses the task only because some cost values are left undefined.

    IPC cost domains define costs only for the pairs that exist (``(= (road-length a b) 3)``
    for real roads); PDDL makes the other actions inapplicable.  UP's validator then
    declines the whole task (UNDEFINED_INITIAL_NUMERIC), though its simulator replays
    plans that only use defined values, and reports it when one does not.
    """
    kind = problem.kind
    if not kind.has_undefined_initial_numeric():
        return False
    kind.unset_initial_state("UNDEFINED_INITIAL_NUMERIC")
    return validator.supports(kind)


def _shortened(text: str, limit: int = 400) -> str:
    """UP prints an unmet goal as the whole goal conjunction: keep reasons to a readable size."""
    return text if len(text) <= limit else text[:limit - 5] + " ..."


def _cost(evaluations: "dict[Any, Any] | None", length: int) -> float:
    if not evaluations:
        return float(length)
    value = next(iter(evaluations.values()))
    number = float(value.constant_value()) if hasattr(value, "constant_value") else float(value)
    return number
