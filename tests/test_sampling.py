"""Low-discrepancy samples: the published first terms of van der Corput and Halton, and cursors."""

from __future__ import annotations

from fractions import Fraction

import pytest

from tamp.sampling import Cursor, halton, radical_inverse, van_der_corput

F = Fraction

# van der Corput in base 2, n = 1, 2, 3, ...: write n in binary and mirror it after the point
# (1 -> 0.1b, 2 -> 0.01b, 3 -> 0.11b, 4 -> 0.001b, ...).  The published opening of the sequence.
VAN_DER_CORPUT = [F(1, 2), F(1, 4), F(3, 4), F(1, 8), F(5, 8), F(3, 8), F(7, 8),
                  F(1, 16), F(9, 16), F(5, 16), F(13, 16), F(3, 16), F(11, 16), F(7, 16), F(15, 16)]
# The same in base 3 (Halton's second coordinate): 1 -> 0.1t, 2 -> 0.2t, 3 = 10t -> 0.01t, ...
BASE_3 = [F(1, 3), F(2, 3), F(1, 9), F(4, 9), F(7, 9), F(2, 9), F(5, 9), F(8, 9),
          F(1, 27), F(10, 27), F(19, 27), F(4, 27)]
# Base 5, for a third Halton coordinate.
BASE_5 = [F(1, 5), F(2, 5), F(3, 5), F(4, 5), F(1, 25), F(6, 25)]


def close(value: float, expected: Fraction) -> bool:
    return value == pytest.approx(float(expected), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("n, expected", list(enumerate(VAN_DER_CORPUT, start=1)))
def test_van_der_corput_first_terms(n: int, expected: Fraction) -> None:
    assert close(van_der_corput(n), expected)
    assert close(radical_inverse(n, 2), expected)


def test_van_der_corput_is_exact_in_binary() -> None:
    # Dyadic fractions are exact floats, so no tolerance is needed in base 2.
    assert [van_der_corput(n) for n in range(1, 16)] == [float(x) for x in VAN_DER_CORPUT]


def test_van_der_corput_of_zero_is_the_origin() -> None:
    assert van_der_corput(0) == 0.0


@pytest.mark.parametrize("n, expected", list(enumerate(BASE_3, start=1)))
def test_radical_inverse_base_3(n: int, expected: Fraction) -> None:
    assert close(radical_inverse(n, 3), expected)


def test_halton_two_and_three_dimensions() -> None:
    for n in range(1, 13):
        point = halton(n, 2)
        assert len(point) == 2
        assert close(point[0], VAN_DER_CORPUT[n - 1]) and close(point[1], BASE_3[n - 1])
    for n in range(1, 7):
        x, y, z = halton(n, 3)
        assert close(x, VAN_DER_CORPUT[n - 1]) and close(y, BASE_3[n - 1]) and close(z, BASE_5[n - 1])


def test_halton_first_points_written_out() -> None:
    expected = [(F(1, 2), F(1, 3)), (F(1, 4), F(2, 3)), (F(3, 4), F(1, 9)), (F(1, 8), F(4, 9)),
                (F(5, 8), F(7, 9)), (F(3, 8), F(2, 9))]
    for n, (x, y) in enumerate(expected, start=1):
        px, py = halton(n, 2)
        assert close(px, x) and close(py, y)


def test_halton_points_are_distinct_and_in_the_unit_square() -> None:
    points = [halton(n, 2) for n in range(1, 200)]
    assert len(set(points)) == len(points)
    assert all(0.0 < c < 1.0 for point in points for c in point)


@pytest.mark.parametrize("dimensions", [0, 17, -1])
def test_halton_rejects_bad_dimensions(dimensions: int) -> None:
    with pytest.raises(ValueError):
        halton(1, dimensions)


def test_cursor_index_0_is_the_first_term_not_the_origin() -> None:
    cursor = Cursor(resolution=4, dimensions=2)
    assert cursor.index == 0
    assert close(cursor.sample()[0], F(1, 2)) and close(cursor.sample()[1], F(1, 3))
    assert cursor.value == 0.5
    assert Cursor(resolution=4).sample() == (0.5,)


def test_cursor_advance_walks_the_sequence() -> None:
    cursor = Cursor(resolution=8)
    values = [cursor.value]
    while cursor.advance():
        values.append(cursor.value)
    assert values == [float(x) for x in VAN_DER_CORPUT[:8]]
    assert cursor.index == 7


def test_cursor_stops_at_its_resolution() -> None:
    cursor = Cursor(resolution=3)
    assert cursor.advance() and cursor.index == 1
    assert cursor.advance() and cursor.index == 2
    assert cursor.advance() is False
    assert cursor.index == 2  # no move at the limit
    assert cursor.value == 0.75  # still the third term
    assert cursor.advance() is False and cursor.index == 2


def test_cursor_of_resolution_one_never_moves() -> None:
    cursor = Cursor(resolution=1)
    assert cursor.advance() is False
    assert cursor.index == 0 and cursor.value == 0.5


def test_cursor_reset_returns_to_the_first_term() -> None:
    cursor = Cursor(resolution=5, dimensions=2)
    cursor.advance()
    cursor.advance()
    assert cursor.index == 2
    cursor.reset()
    assert cursor.index == 0
    assert close(cursor.sample()[1], F(1, 3))
    assert cursor.advance() and cursor.index == 1  # and it walks again after a reset


def test_cursor_at_is_a_new_cursor() -> None:
    cursor = Cursor(resolution=6, dimensions=2)
    other = cursor.at(3)
    assert other.index == 3 and other.resolution == 6 and other.dimensions == 2
    assert cursor.index == 0  # unchanged
    assert close(other.sample()[0], F(1, 8)) and close(other.sample()[1], F(4, 9))
