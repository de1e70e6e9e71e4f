"""A package "installed" by the fake distribution fake-dist through the tamp.attachments entry point."""

from __future__ import annotations

from tamp.attachment import AttachmentPackage

hooks = AttachmentPackage("hooks", initial_state=lambda context: ())


@hooks.checker("can-hook", arity=1, resolution=3)
def can_hook(state: tuple, args: tuple[str, ...], cursor) -> float:
    """Any coat can go on the hook rack (fake-dist marker)."""
    return cursor.value


@hooks.effect("is-hooked", arity=1)
def is_hooked(state: tuple, args: tuple[str, ...], witness: float) -> tuple:
    """Remember where the coat hangs."""
    return tuple(sorted(state + ((args[0], witness),)))
