"""The depth-first search acts on what a failed successor's geometry blamed
(``tamp.search.dfs``), through the toy package ``crates`` (tests/data/toys/toys.py): c1
must go to the goal spot, c2 already stands where the goal wants it but guards a spot
that c1 needs, and c3-c5 are free to move and wanted nowhere.  The landmark count
prefers moving c3-c5 to moving c2 (moving c2 undoes a goal fact), so a search that
ignores the blame tries those first: with the code before this feature, 89 and 130
states were expanded (plans of 88 and 120 steps)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from tamp.validation import validate_plan

ROOT = Path(__file__).resolve().parent.parent
TOYS = ROOT / "tests" / "data" / "toys"
DOMAIN, PROBLEM = TOYS / "crates-domain.pddl", TOYS / "crates-1.pddl"


def solve(guards: str) -> dict:
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(PROBLEM), "--attachments",
                           str(TOYS / "toys.py"), "--option", f"guards={guards}", "--json"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _valid(plan: list[str]) -> bool:
    steps = [tuple(step.strip("()").split()) for step in plan]
    return validate_plan(DOMAIN, PROBLEM, steps).valid


def test_a_pick_blocked_by_a_crate_moves_that_crate_next() -> None:
    """The pick of c1 from back fails, blaming c2 on front: picking c2 is tried next."""
    answer = solve("back>front")
    assert answer["plan"][0] == "(pick c2 front)"
    assert "(pick c1 back)" in answer["plan"]
    assert answer["statistics"]["expansions"] <= 20
    assert _valid(answer["plan"])


def test_a_drop_blocked_while_holding_branches_from_the_state_where_the_hand_was_free() -> None:
    """Dropping c1 on the goal spot fails while c1 is held, blaming c2; nothing the full
    hand can do moves c2, so the search branches from the initial state, where picking c2
    is possible, before trying c1's other drops (its state stays for later)."""
    answer = solve("goal>front")
    plan = answer["plan"]
    assert plan[0] == "(pick c2 front)"
    assert plan.index("(pick c2 front)") < plan.index("(drop c1 goal)")
    assert answer["statistics"]["expansions"] <= 60
    assert _valid(plan)


class _Op:
    """A ground action of the fake space below: its name is its only argument."""

    def __init__(self, index: int, name: str, target: int) -> None:
        self.index, self.args, self.target, self.name = index, (name,), target, f"({name})"


class _ChainOfBlames:
    """A space with no geometry, only its protocol: from the start, a (best) fails blaming
    x, b acts on x and fails blaming y, d acts on y and reaches the goal; c is never needed.
    The second failure comes while the first one's marker waits among the untried."""

    def __init__(self) -> None:
        self.ops = [_Op(0, "a", 1), _Op(1, "b", 2), _Op(2, "c", 3), _Op(3, "d", 4)]
        self.tried: list[str] = []
        self.last = frozenset()

    def initial(self) -> int:
        return 0

    def candidates(self, state: int):
        return [(op, op.target) for op in self.ops] if state == 0 else []

    def realize(self, state: int, op: _Op, symbolic: int):
        self.tried.append(op.args[0])
        self.last = {"a": frozenset({"x"}), "b": frozenset({"y"})}.get(op.args[0], frozenset())
        return None if op.args[0] in ("a", "b", "c") else symbolic

    def blamed_entities(self, state: int, op: _Op) -> frozenset[str]:
        return self.last

    def acts_on(self, state: int, op: _Op, entities: frozenset[str]) -> bool:
        return {"b": "x", "d": "y"}.get(op.args[0]) in entities

    def is_goal(self, state: int) -> bool:
        return state == 4

    def symbolic(self, state: int) -> int:
        return state

    def key(self, state: int) -> int:
        return state


def test_a_second_blame_before_the_first_is_settled_goes_first() -> None:
    from tamp.search import dfs
    from tamp.search.base import Deadline, SearchStatistics

    heuristic_values = {1: 0, 2: 1, 3: 2, 4: 2}
    space = _ChainOfBlames()
    result = dfs.search(space, lambda symbolic: (heuristic_values[symbolic], None), Deadline(10.0),
                        SearchStatistics())
    assert [op.args[0] for op in result.plan] == ["d"]
    assert space.tried == ["a", "b", "d"]  # by the heuristic alone: a, b, c, d
