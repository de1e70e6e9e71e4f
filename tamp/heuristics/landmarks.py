"""Fact landmarks by Zhu and Givan's label propagation, and LAMA's landmark-count heuristic.

A landmark is a fact every plan makes true at some point.  Zhu and Givan (2003) find them
in the delete relaxation from the initial state: each fact gets a *label*, the set of facts
every relaxed way of reaching it passes through.  A fact of the initial state is labelled
with itself; an operator's label is the union of its preconditions' labels; a fact's label
is itself plus the intersection of its achievers' labels.  Labels only shrink once set, so
propagating until nothing changes reaches the fixpoint.  The task's landmarks are the
union of the goals' labels, and each landmark of a goal's label is ordered before that
goal (a natural ordering), as in Fast Downward's ``lm_zg``; facts no operator changes are
left out, as Fast Downward's translator leaves them out of the task.  Labels are bitsets over facts,
so unions and intersections are single integer operations.

The landmark-count heuristic (Richter, Helmert and Westphal 2008; LAMA) is path-dependent:
a landmark is *accepted* on the way to a state when it became true in a state whose
predecessor had accepted all landmarks ordered before it (landmarks true in the initial
state are accepted there).  A state's value is the number of landmarks not accepted, plus
the accepted goal landmarks that are false again (they must be reached once more).  The
search tells the heuristic each transition it makes (``notify``); a state reached along
several paths keeps the landmarks accepted on all of them, as Fast Downward does.
Preferred operators are the applicable operators that achieve a landmark all of whose
predecessors are accepted; when none applies, the relaxed plan's applicable operators
towards those landmarks (FF's preferred operators for that goal).  LAMA's configuration
asks for none (``preferred_operators=False``), as Fast Downward's lama-first does.
"""

from __future__ import annotations

import math

from tamp.heuristics.relaxation import FFHeuristic
from tamp.records import FrozenRecord
from tamp.task import Operator, Task, bits


class LandmarkGraph(FrozenRecord):
    """Fact landmarks (a bitset over facts) and, per landmark fact, its predecessors."""

    __slots__ = _fields = ("landmarks", "parents", "goals")
    landmarks: int
    parents: dict[int, int]  # landmark fact -> bitset of the landmarks ordered before it
    goals: int  # the goal facts (all landmarks)

    def __init__(self, landmarks: int, parents: dict[int, int], goals: int) -> None:
        object.__setattr__(self, "landmarks", landmarks)
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "goals", goals)

    @property
    def facts(self) -> list[int]:
        return bits(self.landmarks)

    def orderings(self) -> list[tuple[int, int]]:
        """(before, after) pairs of landmark facts."""
        return [(before, after) for after, mask in sorted(self.parents.items()) for before in bits(mask)]


def zhu_givan_landmarks(task: Task) -> LandmarkGraph | None:
    """The task's landmarks from its initial state; None if the relaxation cannot reach a goal."""
    labels: dict[int, int] = {fact: 1 << fact for fact in bits(task.init)}
    achievers = [(operator.pre_facts, operator.add_facts) for operator in task.operators if operator.add_facts]
    for operator in task.operators:
        for effect in operator.conditional:
            achievers.append((tuple(sorted(set(operator.pre_facts) | set(effect.pre_facts))), effect.add_facts))
    changed = True
    while changed:
        changed = False
        for pre, add in achievers:
            label = 0
            for fact in pre:
                known = labels.get(fact)
                if known is None:
                    break
                label |= known
            else:
                for fact in add:
                    old = labels.get(fact)
                    new = label | (1 << fact) if old is None else old & (label | (1 << fact))
                    if new != old:
                        labels[fact] = new
                        changed = True
    # Facts no operator changes are true throughout (or never): no landmark worth counting,
    # and Fast Downward's translator removes them from the task before it finds landmarks.
    # An operator that deletes a fact it also adds, or adds one it requires, changes nothing.
    changing = 0
    for operator in task.operators:
        changing |= (operator.add & ~operator.pre) | (operator.delete & ~operator.add)
        for effect in operator.conditional:
            changing |= effect.add | (effect.delete & ~effect.add & ~operator.add)
    landmarks, parents = 0, {}
    for goal in task.goal_facts:
        label = labels.get(goal)
        if label is None:
            return None
        label &= changing
        if not label:
            continue
        landmarks |= label
        before = label & ~(1 << goal)
        if before:
            parents[goal] = parents.get(goal, 0) | before
    return LandmarkGraph(landmarks, parents, task.goal & changing)


class LandmarkCountHeuristic:
    """LAMA's landmark count over Zhu-Givan landmarks (module docstring)."""

    name = "lmcount"
    admissible = False
    path_dependent = True

    def __init__(self, task: Task, preferred_operators: bool = True) -> None:
        self.task = task
        self.preferred_operators = preferred_operators
        self.graph = zhu_givan_landmarks(task)
        self.accepted: dict[int, int] = {}  # state -> landmarks accepted on the way to it
        # hFF towards the landmarks due, for preferred operators: made when first needed, as
        # LAMA asks for none (on tidybot's 30 000 operators it takes 40-60 ms to build).
        self._relaxed: FFHeuristic | None = None
        self._achievers: dict[int, list[Operator]] = {}
        if self.graph is not None and preferred_operators:
            for operator in task.operators:
                for fact in bits(operator.add & self.graph.landmarks):
                    self._achievers.setdefault(fact, []).append(operator)

    def notify(self, parent: int, child: int) -> None:
        """The search went from `parent` to `child`: what `child` has accepted on this path."""
        if self.graph is None:
            return
        before = self.accepted.get(parent)
        if before is None:
            before = self._initial(parent)
        fresh = child & self.graph.landmarks & ~before
        reached = before
        for fact in bits(fresh):
            if not self.graph.parents.get(fact, 0) & ~before:
                reached |= 1 << fact
        known = self.accepted.get(child)
        self.accepted[child] = reached if known is None else known & reached

    def _initial(self, state: int) -> int:
        """A state the search starts from (or never told about): what is true there."""
        accepted = state & self.graph.landmarks
        self.accepted[state] = accepted
        return accepted

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        graph = self.graph
        if graph is None:
            return math.inf, None
        # As Fast Downward's: 0 at a goal state, where landmarks reached before their
        # parents (so never accepted) would otherwise still count and rank a detour first.
        if self.task.is_goal(state):
            return 0.0, None
        accepted = self.accepted.get(state)
        if accepted is None:
            accepted = self._initial(state)
        missing = graph.landmarks & ~accepted
        again = accepted & graph.goals & ~state
        value = missing.bit_count() + again.bit_count()
        if not self.preferred_operators:
            return float(value), None
        return float(value), self._preferred(state, accepted, missing | again)

    def _preferred(self, state: int, accepted: int, needed: int) -> list[Operator] | None:
        """Applicable achievers of the needed landmarks whose predecessors are accepted;
        else FF's preferred operators towards them."""
        leaves = [fact for fact in bits(needed) if not self.graph.parents.get(fact, 0) & ~accepted]
        chosen: dict[int, Operator] = {}
        for fact in leaves:
            for operator in self._achievers.get(fact, ()):
                if operator.applicable(state):
                    chosen[operator.index] = operator
        if chosen:
            return [chosen[index] for index in sorted(chosen)]
        if not leaves:
            return None
        if self._relaxed is None:
            self._relaxed = FFHeuristic(self.task)
        _, preferred = self._relaxed.towards(state, tuple(leaves))
        return preferred
