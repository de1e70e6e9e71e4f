"""An attachment package that reports its own statistics, for tests/test_package_statistics.py.

Domain and problem: ``tests/data/counting/``.  The checker counts its calls in a counter the
run's initial state carries (so two runs in one process never mix).  ``--option
stats=MODE`` says how the statistics hooks answer: ``ok`` (default) the counts and a line
about them; ``raise``: the statistics hook raises a RuntimeError; ``list``: it returns a
list, not a dict; ``nested``: a dict holding a dict; ``text-raise``: the figures are fine
but the text hook raises.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tamp.attachment import AttachmentPackage, ProblemContext

counting = AttachmentPackage("counting")
counting.option("stats", "how the statistics hooks answer: ok, raise, list, nested or text-raise")


@dataclass
class Counter:
    calls: int = 0


@dataclass(frozen=True)
class CountingState:
    """Which things are gone; the run's mode and counter ride along, not compared."""

    gone: frozenset[str]
    mode: str = field(compare=False)
    counter: Counter = field(compare=False, hash=False)


@counting.initial_state
def start(context: ProblemContext) -> CountingState:
    return CountingState(frozenset(), context.options.get("stats", "ok"), Counter())


@counting.checker("can-go", arity=1, resolution=3)
def can_go(state: CountingState, args: tuple[str, ...], cursor) -> object:
    """True from the second sample on, so that a run calls it more than once."""
    state.counter.calls += 1
    return cursor.index if cursor.index >= 1 else None


@counting.effect("is-gone", arity=1)
def is_gone(state: CountingState, args: tuple[str, ...], witness: object) -> CountingState:
    return CountingState(state.gone | {args[0]}, state.mode, state.counter)


@counting.statistics
def figures(state: CountingState) -> object:
    if state.mode == "raise":
        raise RuntimeError("the counter broke")
    if state.mode == "list":
        return [state.counter.calls]
    if state.mode == "nested":
        return {"calls": {"all": state.counter.calls}}
    return {"checker_calls": state.counter.calls, "share": 0.5, "mode": state.mode}


@counting.statistics_text
def figures_text(figures: dict) -> list[str]:
    if figures["mode"] == "text-raise":
        raise ValueError("no text today")
    return [f"the checker was called {figures['checker_calls']} time(s)"]
