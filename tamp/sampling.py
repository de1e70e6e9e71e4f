"""Low-discrepancy samples for geometric choices: van der Corput (1-D) and Halton (n-D).

A ``Cursor`` is a resettable index into a Halton sequence over [0, 1)^n.  Index 0 gives the
sequence's first term after the origin (1/2 in base 2), so a cursor never offers the
degenerate corner point.  The planner moves cursors during geometric backtracking; an
attachment only reads ``cursor.sample()`` and maps it to its own domain (an angle in
[0, 2*pi), a position in a rectangle, ...).
"""

from __future__ import annotations

from dataclasses import dataclass

PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53)


def radical_inverse(n: int, base: int) -> float:
    """The van der Corput term of ``n`` in ``base``: the digits of n mirrored after the point."""
    result = 0.0
    scale = 1.0 / base
    while n > 0:
        n, digit = divmod(n, base)
        result += digit * scale
        scale /= base
    return result


def van_der_corput(n: int) -> float:
    return radical_inverse(n, 2)


def halton(n: int, dimensions: int) -> tuple[float, ...]:
    if not 1 <= dimensions <= len(PRIMES):
        raise ValueError(f"Halton points have 1 to {len(PRIMES)} dimensions, not {dimensions}")
    return tuple(radical_inverse(n, PRIMES[d]) for d in range(dimensions))


@dataclass
class Cursor:
    """Position ``index`` (0 <= index < resolution) in the Halton sequence of ``dimensions``."""

    resolution: int
    dimensions: int = 1
    index: int = 0

    def sample(self) -> tuple[float, ...]:
        return halton(self.index + 1, self.dimensions)

    @property
    def value(self) -> float:
        """The first coordinate: the van der Corput term, for one-dimensional choices."""
        return radical_inverse(self.index + 1, 2)

    def advance(self) -> bool:
        """Move to the next sample; False (and no move) when the resolution is used up."""
        if self.index + 1 >= self.resolution:
            return False
        self.index += 1
        return True

    def reset(self) -> None:
        self.index = 0

    def at(self, index: int) -> "Cursor":
        return Cursor(self.resolution, self.dimensions, index)
