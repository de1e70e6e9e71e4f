"""Plain data classes for the classical path, without ``dataclasses`` (issue 10: start-up).

Importing ``dataclasses`` costs about 10 ms, because it imports ``inspect`` and with it
``ast``, ``dis`` and ``tokenize``; each decorated class then costs a fraction of a
millisecond more to build.  That is more than the whole gap to pyperplan on a small
problem, and a classical run uses none of what ``dataclasses`` does beyond writing the
methods.  So the classes that every ``tamp solve`` builds (the ground task, the search's
results, the loader's records) derive from ``Record`` and write their ``__init__`` out;
``Record`` gives what ``@dataclass`` gave them: the same repr and equality by fields,
``FrozenRecord`` the frozen classes' refusal to assign, and ``replace`` and ``as_dict``
stand in for the functions of ``dataclasses`` of the same names.

The modules of attachment domains (``tamp.attachment``, ``tamp.geometric``, ...) keep
``@dataclass``: those runs import far slower libraries anyway.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # a TypeVar bound to a string compiles it: 3 ms at start-up
    from typing import TypeVar

    R = TypeVar("R", bound="Record")


class Record:
    """A class whose fields, in order, are ``_fields``: what ``__init__`` takes, ``repr``
    shows and equality compares (as ``@dataclass``: same class and equal field tuples).
    As a non-frozen dataclass with equality, a record is unhashable."""

    __slots__ = ()
    _fields: tuple[str, ...] = ()

    def __repr__(self) -> str:
        shown = ", ".join(f"{name}={getattr(self, name)!r}" for name in self._fields)
        return f"{type(self).__qualname__}({shown})"

    def _values(self) -> tuple[Any, ...]:
        return tuple(getattr(self, name) for name in self._fields)

    def __eq__(self, other: object) -> bool:
        if other.__class__ is self.__class__:
            return self._values() == other._values()  # type: ignore[attr-defined]
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]


class FrozenRecord(Record):
    """A record whose fields cannot be assigned after ``__init__`` (as ``frozen=True``:
    ``AttributeError``, which ``dataclasses.FrozenInstanceError`` derives from).  Its
    subclasses use ``__slots__`` and set their fields with ``object.__setattr__``; copy
    and pickle go through ``__getstate__``/``__setstate__``, as a frozen slotted dataclass's do."""

    __slots__ = ()

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"cannot delete field {name!r}")

    def __getstate__(self) -> list[Any]:
        return [getattr(self, name) for name in type(self).__slots__]

    def __setstate__(self, state: list[Any]) -> None:
        for name, value in zip(type(self).__slots__, state):
            object.__setattr__(self, name, value)


def replace(record: R, **changes: Any) -> R:
    """A new record with the fields of ``record`` but ``changes`` (``dataclasses.replace``)."""
    return type(record)(**{**{name: getattr(record, name) for name in record._fields}, **changes})


def as_dict(record: Record) -> dict[str, Any]:
    """The fields as a dict, in order (``dataclasses.asdict`` for records of plain values:
    the values are not copied)."""
    return {name: getattr(record, name) for name in record._fields}
