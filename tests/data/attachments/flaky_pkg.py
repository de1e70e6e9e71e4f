"""An attachment package whose functions raise, for the error-reporting tests.

``flaky.can-fit`` says no at cursor index 0, raises at index 1 and would say yes at index 2:
a planner that read the exception as "false" would go on to index 2 and find a plan.  For the
disc named ``boom`` the checker says yes at once and the effect applier raises instead.
"""

from __future__ import annotations

from tamp.attachment import AttachmentPackage, ProblemContext

flaky = AttachmentPackage("flaky")


@flaky.initial_state
def nothing_placed(context: ProblemContext) -> tuple[tuple[str, ...], ...]:
    return ()


@flaky.checker("can-fit", arity=2, resolution=4)
def can_fit(state: tuple, args: tuple[str, ...], cursor) -> int | None:
    """No at index 0, an error at index 1, yes at index 2."""
    if args[0] == "boom" or cursor.index == 2:
        return cursor.index
    if cursor.index == 1:
        raise ZeroDivisionError("the fit test divided by zero")
    return None


@flaky.effect("is-fit", arity=2)
def is_fit(state: tuple, args: tuple[str, ...], witness: int) -> tuple:
    """Record the disc, except the one named boom."""
    if args[0] == "boom":
        raise KeyError("no slot recorded for boom")
    return state + (args,)
