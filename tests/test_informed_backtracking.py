"""Informed geometric backtracking: conflict sets and jumps worked out by hand, the goal's
checkers, actions with several checkers, and API misuse.

The trays package (``attachments/trays``) maps a cursor sample v to a disc centre
``lower + r + v * (L - 2r)`` and fails with the first disc (by name) that the new disc would
overlap, blaming only that disc; the effect declares that a disc's entity depends on its
sample alone.  Cursor index i reads the van der Corput term of i + 1: 1/2, 1/4, 3/4, 1/8.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tamp.planner import solve

ROOT = Path(__file__).resolve().parent.parent
TRAYS = ROOT / "pddl" / "trays"
TOYS = ROOT / "tests" / "data" / "toys"
TOY_PACKAGES = (str(TOYS / "toys.py"),)

# --- one episode, worked out by hand ------------------------------------------------------
# Tray [0, 11].  d1, d3: radius 2, centre 2 + 7v.  d2: radius 0.5, centre 0.5 + 10v.
#   index:        0      1      2      3        (v = 1/2, 1/4, 3/4, 1/8)
#   d1, d3:      5.5    3.75   7.25   2.875
#   d2:          5.5    3.0    8.0    1.75
# Clearances: d1-d3 >= 4, d2 to d1 or d3 >= 2.5.  The chain is place d1, place d2, place d3.
# Trace entries: (step, index, success, source); every entry below is during backtracking
# except those of the forward realization, which come first.
EPISODE_TRACE = [
    (1, 0, True, "call"),      # d1 = 5.5
    (2, 0, False, "call"),     # d2 5.5: on d1
    (2, 1, True, "call"),      # d2 = 3.0 (2.5 from d1)
    (3, 0, False, "call"),     # d3 5.5, 3.75, 7.25, 2.875: all blamed on d1
    (3, 1, False, "call"),
    (3, 2, False, "call"),
    (3, 3, False, "call"),
    # backtracking: the last step's failures again, from the memo: conflict set {d1}
    (3, 0, False, "cache"), (3, 1, False, "cache"), (3, 2, False, "cache"), (3, 3, False, "cache"),
    # jump over d2 (it cannot move d1): d1 tries index 1 -> 3.75
    (1, 1, True, "call"),
    (2, 1, False, "call"),     # d2 first tries the index that worked (1 -> 3.0): 0.75 from d1
    (2, 0, False, "call"),     # 5.5: 1.75 from d1
    (2, 2, True, "call"),      # 8.0: 4.25 from d1
    (3, 0, False, "call"),     # 5.5, 3.75, 7.25 (3.5), 2.875: all on d1 again
    (3, 1, False, "call"),
    (3, 2, False, "call"),
    (3, 3, False, "call"),
    # jump over d2 again: d1 index 2 -> 7.25
    (1, 2, True, "call"),
    (2, 2, False, "call"),     # d2 8.0: 0.75 from d1
    (2, 0, False, "call"),     # 5.5: 1.75 from d1
    (2, 1, True, "call"),      # 3.0: 4.25 from d1
    (3, 0, False, "call"),     # on d1
    (3, 1, False, "call"),     # 3.75: 3.5 from d1
    (3, 2, False, "call"),     # on d1
    (3, 3, False, "call"),     # 2.875: clear of d1 (4.375) but 0.125 from d2: blamed on d2
    # conflict {d1, d2}: the newest is d2, which tries its last index 3 -> 1.75
    (2, 3, True, "call"),
    # d3 afresh: 5.5, 3.75, 7.25 were blamed on d1 alone, which has not moved: stored nogoods
    (3, 0, False, "nogood"),
    (3, 1, False, "nogood"),
    (3, 2, False, "nogood"),
    (3, 3, False, "call"),     # 2.875: 1.125 from d2 (a new d2: a call)
    # d2 has no index left; its conflicts {d1}: back to d1, index 3 -> 2.875
    (1, 3, True, "call"),
    (2, 3, False, "call"),     # d2 1.75: 1.125 from d1
    (2, 0, True, "call"),      # 5.5: 2.625 from d1
    (3, 0, False, "call"),     # 5.5: 2.625 from d1 (a new d1: calls again)
    (3, 1, False, "call"),     # 3.75: 0.875 from d1
    (3, 2, False, "call"),     # 7.25: clear of d1 (4.375), 1.75 from d2: blamed on d2
    (3, 3, False, "call"),     # on d1
    (2, 1, False, "call"),     # conflict {d1, d2}: d2 goes on, 3.0: 0.125 from d1
    (2, 2, True, "call"),      # 8.0: 5.125 from d1
    (3, 0, False, "nogood"),   # 5.5, 3.75: blamed on d1 = 2.875 before
    (3, 1, False, "nogood"),
    (3, 2, False, "call"),     # 7.25: 0.75 from the new d2
    (3, 3, False, "nogood"),   # on d1
    # d2 used up (conflicts {d1}); d1 used up with no conflict left: the chain has no solution
]


def _space_and_steps(tmp_path: Path, backtracker):
    from attachments.trays import initial_state
    from tamp.attachment import ProblemContext
    from tamp.hybrid import HybridSpace
    from tamp.loading import load

    domain = TRAYS / "domain.pddl"
    problem = TRAYS / "tight-3.pddl"
    scene = tmp_path / "episode.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [11.0]\n[discs.d1]\nradius = 2.0\n'
                     '[discs.d2]\nradius = 0.5\n[discs.d3]\nradius = 2.0\n')
    loaded = load(domain, problem)
    context = ProblemContext(domain, problem, loaded.objects, loaded.init_atoms, loaded.goal_atoms,
                             {"scene": str(scene)})
    space = HybridSpace(loaded.task, loaded.bindings, initial_state(context), {"can-place": 4}, backtracker,
                        trace=True)
    operators = {op.name: op for op in loaded.task.operators}

    def step(state, disc: str):
        operator = operators[f"(place {disc} t1)"]
        return space.realize(state, operator, operator.apply(state.symbolic))
    return space, step


def test_an_episode_jumps_over_choices_that_cannot_help(tmp_path: Path) -> None:
    from tamp.backtracking.informed import InformedBacktracker

    space, step = _space_and_steps(tmp_path, InformedBacktracker(budget=None))
    first = step(space.initial(), "d1")
    second = step(first, "d2")
    assert step(second, "d3") is None
    assert [(e.step, e.index, e.success, e.source) for e in space.trace] == EPISODE_TRACE
    assert space.statistics.backjumps == 2  # from d3 straight to d1, twice
    assert space.statistics.geometric_backtracks == 1


def test_an_episode_stops_at_its_budget_and_asks_for_another_search(tmp_path: Path) -> None:
    from tamp.backtracking.informed import InformedBacktracker

    backtracker = InformedBacktracker(budget=16 // 3)  # per geometric action: 15 for the chain of three
    space, step = _space_and_steps(tmp_path, backtracker)
    assert step(step(step(space.initial(), "d1"), "d2"), "d3") is None
    trace = [(e.step, e.index, e.success, e.source) for e in space.trace]
    assert trace == EPISODE_TRACE[:len(trace)] and len(trace) < len(EPISODE_TRACE)
    # The budget is looked at when the episode jumps: 12 failed calls before the first jump to d2,
    # 13 at the jump back to d1, then d2 5.5 and three of d3's samples fail: 18 > 16 at the next
    # jump (the trays checker does not defer, so each failed call is costly).  The budget is 5 per
    # geometric action of the chain: 15.
    failed_calls = sum(not e.success and e.source == "call" and e.backtracking for e in space.trace)
    assert failed_calls == 18 and backtracker.cut and space.statistics.episodes_cut == 1
    assert space.deepen() and backtracker.budget == 10 and not backtracker.cut
    assert not space.deepen()  # nothing was cut since: the verdict would be final


def test_the_odometer_on_the_same_chain_makes_far_more_calls(tmp_path: Path) -> None:
    from tamp.backtracking.chronological import ChronologicalBacktracker

    space, step = _space_and_steps(tmp_path, ChronologicalBacktracker())
    assert step(step(step(space.initial(), "d1"), "d2"), "d3") is None
    calls = space.statistics.configurations + space.statistics.failed_configurations
    informed_calls = sum(source == "call" for _, _, _, source in EPISODE_TRACE)
    # The odometer re-places d2 under every d1 and re-tries every d3 sample each time.
    assert (informed_calls, calls) == (35, 52)
    assert space.statistics.backjumps == 0


# --- conflict sets by hand --------------------------------------------------------------------
# The hand domain alternates a symbolic pick with a geometric place, so chain positions are
# 0 pick d1, 1 place d1, 2 pick d2, 3 place d2, 4 pick d3, 5 place d3.

def _hand_episode(tmp_path: Path):
    from attachments.trays import initial_state
    from tamp.attachment import ProblemContext
    from tamp.backtracking.chain import Chain
    from tamp.backtracking.informed import Episode, InformedBacktracker
    from tamp.hybrid import HybridSpace
    from tamp.loading import load

    domain = TRAYS / "hand-domain.pddl"
    problem = TRAYS / "hand-tight-2.pddl"
    scene = tmp_path / "hand.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [20.0]\n'
                     + "".join(f"[discs.d{k}]\nradius = 1.0\n" for k in (1, 2, 3)))
    problem_text = problem.read_text().replace("d1 d2 - disc", "d1 d2 d3 - disc").replace(
        "(free d2)", "(free d2) (free d3)")
    problem3 = tmp_path / "hand-3.pddl"
    problem3.write_text(problem_text)
    loaded = load(domain, problem3)
    context = ProblemContext(domain, problem3, loaded.objects, loaded.init_atoms, loaded.goal_atoms,
                             {"scene": str(scene)})
    space = HybridSpace(loaded.task, loaded.bindings, initial_state(context), {}, InformedBacktracker())
    operators = {op.name: op for op in loaded.task.operators}
    state = space.initial()
    for name in ("(pick d1)", "(place d1 t1)", "(pick d2)", "(place d2 t1)", "(pick d3)"):
        operator = operators[name]
        state = space.realize(state, operator, operator.apply(state.symbolic))
        assert state is not None
    last = operators["(place d3 t1)"]
    chain = Chain.for_action(state, space.spec_of, last, last.apply(state.symbolic))
    return Episode(space.calls, chain)


def test_conflict_sets_follow_the_culprits_writers(tmp_path: Path) -> None:
    from tamp.attachment import Failure

    episode = _hand_episode(tmp_path)
    assert episode.geometric == [1, 3, 5]
    # d1's entity was set by place d1 (position 1) from its sample alone.
    assert episode._explain(5, Failure("disc-overlap", frozenset({"d1"}))) == {1}
    assert episode._explain(5, Failure("disc-overlap", frozenset({"d2"}))) == {3}
    assert episode._explain(5, Failure("disc-overlap", frozenset({"d1", "d2"}))) == {1, 3}
    # Nothing blamed: no earlier choice can help.  Unknown: every earlier choice is a suspect.
    assert episode._explain(5, Failure("tray-too-small", frozenset())) == set()
    assert episode._explain(5, Failure("unknown", None)) == {1, 3}
    # A disc that no action touched (d3 is not placed yet) and a name that is no entity.
    assert episode._explain(5, Failure("x", frozenset({"d3", "t1"}))) == set()
    # Before place d2, only place d1 can have set d1.
    assert episode._explain(3, Failure("disc-overlap", frozenset({"d1"}))) == {1}
    assert episode._explain(3, Failure("unknown", None)) == {1}


def test_undeclared_effects_are_compared_through_the_entities(tmp_path: Path) -> None:
    from tamp.attachment import Failure

    from tamp.backtracking.informed import Episode

    declared = _hand_episode(tmp_path)
    for spec in declared.chain.specs:  # forget the declarations: the planner must diff the states
        for call in spec.effects:
            object.__setattr__(call.attachment, "changes", None)
    try:
        episode = Episode(declared.calls, declared.chain)
        assert not episode.static
        # Place d2 changed d2 (seen in the entities), computed from anything before it.
        assert episode._explain(5, Failure("disc-overlap", frozenset({"d2"}))) == {1, 3}
        assert episode._explain(5, Failure("disc-overlap", frozenset({"d1"}))) == {1}
    finally:
        for spec in episode.chain.specs:
            for call in spec.effects:
                object.__setattr__(call.attachment, "changes", ((0, ()),))


def test_a_reads_hook_narrows_what_a_seen_change_is_computed_from(tmp_path: Path) -> None:
    from tamp.attachment import Failure

    from tamp.backtracking.informed import Episode

    declared = _hand_episode(tmp_path)
    asked = []

    def sample_alone(before, after, args, changed):
        asked.append((args, changed))
        return {name: () for name in changed}

    def hooks(reads) -> None:
        for spec in declared.chain.specs:
            for call in spec.effects:
                object.__setattr__(call.attachment, "changes", None)
                object.__setattr__(call.attachment, "reads", reads)
    try:
        hooks(sample_alone)
        episode = Episode(declared.calls, declared.chain)
        # Place d2 changed d2 from its sample alone, as the hook says: only place d2 can help.
        assert episode._explain(5, Failure("disc-overlap", frozenset({"d2"}))) == {3}
        assert (("d2", "t1"), frozenset({"d2"})) in asked
        hooks(lambda before, after, args, changed: {})  # says nothing of d2: anything
        assert Episode(declared.calls, declared.chain)._explain(5, Failure("o", frozenset({"d2"}))) == {1, 3}
        hooks(lambda before, after, args, changed: {name: ("d1",) for name in changed})
        assert Episode(declared.calls, declared.chain)._explain(5, Failure("o", frozenset({"d2"}))) == {1, 3}
    finally:
        for spec in declared.chain.specs:
            for call in spec.effects:
                object.__setattr__(call.attachment, "changes", ((0, ()),))
                object.__setattr__(call.attachment, "reads", None)


def test_a_reads_hook_needs_its_effect_and_no_declared_changes() -> None:
    from tamp.attachment import AttachmentPackage

    package = AttachmentPackage("p")
    with pytest.raises(ValueError, match="declare the effect p.moved first"):
        package.reads("moved")(lambda *args: {})
    package.effect("placed", arity=1, changes={0: ()})(lambda state, args, witness: state)
    with pytest.raises(ValueError, match="declares its changes already"):
        package.reads("placed")(lambda *args: {})
    package.effect("moved", arity=1)(lambda state, args, witness: state)
    package.reads("moved")(hook := lambda *args: {})
    assert package.attachments["p.moved"].reads is hook


# --- the goal's checkers, several checkers, misuse ------------------------------------------

@pytest.mark.parametrize("backtracking", ["informed", "chronological"])
def test_a_failing_goal_checker_makes_the_planner_revisit_choices(backtracking: str) -> None:
    result = solve(TOYS / "lamps-domain.pddl", TOYS / "lamps-1.pddl", attachments=TOY_PACKAGES,
                   backtracking=backtracking)
    assert result.status == "solved" and result.plan == [("put", "l1")]
    assert result.details[0]["cursor_index"] == 1 and result.details[0]["witness"] == 0.25  # not 0.5
    assert result.statistics["geometry"]["geometric_backtracks"] == 1


def test_without_backtracking_the_goal_checker_fails() -> None:
    result = solve(TOYS / "lamps-domain.pddl", TOYS / "lamps-1.pddl", attachments=TOY_PACKAGES,
                   backtracking="off")
    assert result.status == "unsolvable"


@pytest.mark.parametrize("backtracking", ["informed", "chronological", "off"])
def test_an_action_with_two_checkers_tries_every_combination(backtracking: str) -> None:
    result = solve(TOYS / "dials-domain.pddl", TOYS / "dials-1.pddl", attachments=TOY_PACKAGES,
                   backtracking=backtracking, trace=True)
    assert result.status == "solved"
    # Joint index i = first + 3 * second: the working pair (2, 1) is index 5, after 0 .. 4 failed.
    assert result.details[0]["cursor_index"] == 5 and result.details[0]["witness"] == [2, 1]
    assert [e["index"] for e in result.statistics["trace"]] == [0, 1, 2, 3, 4, 5]


@pytest.mark.parametrize("backtracking", ["informed", "chronological"])
def test_costlier_stages_wait_until_every_action_passed_the_cheaper_ones(backtracking: str, tmp_path: Path) -> None:
    log = tmp_path / "stages.log"
    result = solve(TOYS / "stages-domain.pddl", TOYS / "stages-1.pddl", attachments=TOY_PACKAGES,
                   backtracking=backtracking, options={"log": str(log)})
    forward = ["ik a 0.5", "path a 0.5", "ik b 0.5", "ik b 0.25"]  # the search realizes each action at once
    if backtracking == "informed":
        # b's failures (memoised) blame a, which moves to 0.25; b first tries the sample it tried
        # last (index 1, 0.25); both "ik" stages pass before either "path" runs.
        assert [d["witness"] for d in result.details] == [0.25, 0.25]
        assert log.read_text().splitlines() == forward + ["ik a 0.25", "ik b 0.25", "path a 0.25", "path b 0.25"]
    else:  # the odometer finishes every sample at once, nothing memoised, b from index 0
        assert [d["witness"] for d in result.details] == [0.25, 0.5]
        assert log.read_text().splitlines() == forward + ["ik a 0.25", "path a 0.25", "ik b 0.5", "path b 0.5"]
    assert result.status == "solved"


@pytest.mark.parametrize("backtracking", ["informed", "chronological", "off"])
def test_informed_backtracking_tries_samples_in_the_checkers_preferred_order(backtracking: str) -> None:
    result = solve(TOYS / "ranked-domain.pddl", TOYS / "ranked-1.pddl", attachments=TOY_PACKAGES,
                   backtracking=backtracking)
    assert result.status == "solved"
    # The preference rates index i as -i: the informed mode takes index 3 (0.125) first; the
    # odometer keeps the cursor order.
    assert result.details[0]["cursor_index"] == (3 if backtracking == "informed" else 0)


def test_a_preference_that_does_not_rate_every_sample_is_the_packages_error() -> None:
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(TOYS / "ranked-bad-domain.pddl"),
                           str(TOYS / "ranked-bad-1.pddl"), "--attachments", str(TOYS / "toys.py")],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "preference of ranked.can-put-badly" in done.stderr and "1 ratings for 4 samples" in done.stderr


def test_an_effect_that_returns_an_unhashable_state_is_the_packages_error() -> None:
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(TOYS / "broken-domain.pddl"),
                           str(TOYS / "broken-1.pddl"), "--attachments", str(TOYS / "toys.py")],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "broken.as-list" in done.stderr and "not hashable" in done.stderr and "package broken" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("backtracking", ["informed", "chronological", "off"])
def test_the_backtracking_option_on_the_command_line(backtracking: str) -> None:
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(TRAYS / "domain.pddl"),
                           str(TRAYS / "tight-2.pddl"), "--backtracking", backtracking],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == (3 if backtracking == "off" else 0), done.stdout + done.stderr
    assert f"geometric backtracking {backtracking}" in done.stdout


def test_contradictory_backtracking_options_are_an_input_error() -> None:
    done = subprocess.run([sys.executable, "-m", "cli.main", "solve", str(TRAYS / "domain.pddl"),
                           str(TRAYS / "tight-2.pddl"), "--backtracking", "informed", "--no-geometric-backtracking"],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == 2 and "contradicts" in done.stderr


def test_a_sample_that_leads_where_a_failed_one_led_is_not_followed_again(tmp_path: Path) -> None:
    """d1 (radius 2) fills the tray [0, 4] exactly: every sample puts it at 2, where d2 cannot
    go.  The episode for d2 jumps to d1, whose other samples lead to the same state with d1
    (d2's culprit) where it was, so d2 is not tried again after any of them."""
    from attachments.trays import initial_state
    from tamp.attachment import ProblemContext
    from tamp.backtracking.informed import InformedBacktracker
    from tamp.hybrid import HybridSpace
    from tamp.loading import load

    scene = tmp_path / "full.toml"
    scene.write_text('[trays.t1]\nlower = [0.0]\nupper = [4.0]\n[discs.d1]\nradius = 2.0\n'
                     '[discs.d2]\nradius = 0.5\n[discs.d3]\nradius = 0.5\n')
    domain, problem = TRAYS / "domain.pddl", TRAYS / "tight-3.pddl"
    loaded = load(domain, problem)
    context = ProblemContext(domain, problem, loaded.objects, loaded.init_atoms, loaded.goal_atoms,
                             {"scene": str(scene)})
    space = HybridSpace(loaded.task, loaded.bindings, initial_state(context), {"can-place": 4},
                        InformedBacktracker(budget=None), trace=True)
    operators = {op.name: op for op in loaded.task.operators}
    place_d1, place_d2 = operators["(place d1 t1)"], operators["(place d2 t1)"]
    first = space.realize(space.initial(), place_d1, place_d1.apply(space.initial().symbolic))
    assert first is not None
    assert space.realize(first, place_d2, place_d2.apply(first.symbolic)) is None
    backtracking = [(e.step, e.index, e.success) for e in space.trace if e.backtracking]
    # d2's four failures again (from the memo), then d1's other samples, each a dead end.
    assert backtracking == [(2, 0, False), (2, 1, False), (2, 2, False), (2, 3, False),
                            (1, 1, True), (1, 2, True), (1, 3, True)]
