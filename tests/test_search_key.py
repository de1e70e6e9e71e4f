"""A geometric state's ``search_key``: what duplicate detection compares (tamp.hybrid)."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from tamp.geometric import AttachmentFailure, HybridState, search_key
from tamp.hybrid import HybridSpace


@dataclass(frozen=True)
class ArmAndBox:
    """A toy geometry: where an arm was left, which does not matter, and where a box is."""

    arm: float
    box: float

    def search_key(self) -> float:
        return self.box


@dataclass(frozen=True)
class Broken:
    def search_key(self) -> float:
        raise ZeroDivisionError("no key")


def test_states_that_differ_only_outside_their_search_key_are_one_state() -> None:
    left, right = HybridState(3, ArmAndBox(0.1, 2.0)), HybridState(3, ArmAndBox(0.7, 2.0))
    assert left.geometry != right.geometry
    assert HybridSpace.key(left) == HybridSpace.key(right)
    assert HybridSpace.key(HybridState(3, ArmAndBox(0.1, 2.5))) != HybridSpace.key(left)
    assert HybridSpace.key(HybridState(4, ArmAndBox(0.1, 2.0))) != HybridSpace.key(left)  # other facts


def test_without_a_search_key_the_whole_state_is_the_key() -> None:
    assert search_key((1, 2)) == (1, 2)


def test_a_search_key_that_raises_ends_the_run_as_an_attachment_failure() -> None:
    with pytest.raises(AttachmentFailure, match="search_key"):
        search_key(Broken())
