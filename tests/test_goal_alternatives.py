"""A disjunctive goal with attachments is searched one alternative at a time, in turns
(``tamp.search.alternatives``): the toy package ``gates`` shuts the gate of the alternative
the heuristic prefers, so the search must turn to the other one."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from tamp.grounding import GOAL_ACTION
from tamp.loading import load
from tamp.search.alternatives import goal_operators, task_for

ROOT = Path(__file__).resolve().parent.parent
TOYS = ROOT / "tests" / "data" / "toys"
DOMAIN, PROBLEM = TOYS / "gates-domain.pddl", TOYS / "gates-1.pddl"


def solve(*extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cli.main", "solve", str(DOMAIN), str(PROBLEM),
                           "--attachments", str(TOYS / "toys.py"), *extra],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_each_alternative_becomes_the_goal_of_its_own_task_with_the_goal_actions_blocked() -> None:
    task = load(DOMAIN, PROBLEM, (str(TOYS / "toys.py"),)).task
    goals = goal_operators(task, GOAL_ACTION)
    assert len(goals) == 2
    by_size = sorted(goals, key=lambda op: len(op.pre_facts))
    one, three = (task_for(task, goal, GOAL_ACTION) for goal in by_size)
    assert sorted(one.facts[f] for f in one.goal_facts) == [task.facts[f] for f in by_size[0].pre_facts]
    assert len(three.goal_facts) == 3
    everything = (1 << len(task.facts)) - 1  # every fact of the original task true
    for variant in (one, three):
        assert len(variant.operators) == len(task.operators)
        assert [op.index for op in variant.operators] == [op.index for op in task.operators]
        blocked = [op for op in variant.operators if op.schema == GOAL_ACTION]
        assert blocked and not any(op.applicable(everything) for op in blocked)
        assert variant.is_goal(variant.goal) and not variant.is_goal(0)


def test_the_preferred_alternative_is_given_up_when_its_gate_is_shut() -> None:
    done = solve("--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["plan"] == ["(pass g1)"]
    assert result["statistics"]["goal_alternatives"] == {"alternatives": 2, "solved": 1, "turns": 1, "exhausted": []}
    shut = solve("--json", "--option", "shut=g1")
    assert shut.returncode == 0, shut.stderr
    result = json.loads(shut.stdout)
    assert sorted(result["plan"]) == ["(pass g2)", "(pass g3)", "(pass g4)"]
    assert result["statistics"]["goal_alternatives"]["solved"] == 2
    assert result["statistics"]["goal_alternatives"]["exhausted"] == [1]


def test_no_plan_exists_when_every_alternative_is_exhausted() -> None:
    done = solve("--option", "shut=g1,g3")
    assert done.returncode == 3, done.stderr
    assert "Goal alternatives: 2, searched in turns: none solved after 2 turn(s); exhausted: 1, 2." in done.stdout
