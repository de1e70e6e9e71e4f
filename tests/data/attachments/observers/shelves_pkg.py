"""A toy package whose world disagrees with the problem file: box1 is on shelf2, though
the problem says shelf1 (tests/test_observers.py)."""

from tamp.attachment import AttachmentPackage, ProblemContext

shelves = AttachmentPackage("shelves")
SEEN = frozenset({("box1", "shelf2"), ("box2", "shelf3")})


@shelves.initial_state
def where_boxes_are(context: ProblemContext) -> frozenset[tuple[str, str]]:
    return SEEN


@shelves.observer("on-shelf", arity=2)
def on_shelf(state: frozenset[tuple[str, str]], args: tuple[str, ...]) -> bool:
    """?b stands on ?s in the package's world."""
    return tuple(args) in state


@shelves.checker("can-move", arity=2)
def can_move(state: frozenset[tuple[str, str]], args: tuple[str, ...], cursor: object) -> bool:
    """Any box can go anywhere."""
    return True


@shelves.effect("is-moved", arity=2)
def is_moved(state: frozenset[tuple[str, str]], args: tuple[str, ...], witness: object) -> frozenset[tuple[str, str]]:
    """The box stands on the new shelf."""
    box, shelf = args
    return frozenset((b, s) for b, s in state if b != box) | {(box, shelf)}
