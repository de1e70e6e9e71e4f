"""Informed geometric backtracking: conflict-directed backjumping along the action sequence.

The chronological odometer (``chronological.py``) treats every earlier choice as a suspect
for every failure.  Here a failed sample is explained: the checker's ``Failure`` names the
entities of the state that made it fail, and each effect is known to change certain
entities (declared by the attachment, or seen by comparing ``entities()`` before and
after).  The *provenance* of an entity at a position is the set of earlier choices that can
change its value there: the newest step that set it, plus the provenance of whatever that
step computed the new value from.  So every failure yields a *conflict set* of positions,
and when a position has tried all its samples the search jumps straight to the newest
position of its conflict set (Prosser's conflict-directed backjumping), merging the rest of
the set into that position's own.  Positions in between are skipped; when the search comes
down again they first try the sample that worked for them before (their witness is kept if
their check still holds), then the others.

Completeness relative to the resolution: the jump from position p to h = max(conflict(p))
skips only assignments of positions after h, none of which can change a culprit of any of
p's failures (otherwise it would be in the conflict set), and a failure's culprits decide
it.  So every skipped combination fails as p did, and the search visits, for each surviving
prefix, every sample of every position: it finds a working assignment of the sequence
exactly when the chronological odometer does.  Memoised answers and stored failure
explanations (``tamp.geometric.Memo``) only replace calls whose answers are known, and
deferred parts (IK, motion plans) are settled, oldest first and each in the state where its
action really happens, before a sequence is accepted; one that fails counts as a failed
sample of its position.

A position's sample that leads where one of its earlier samples led when the rest of the
chain failed (the same search key, ``tamp.attachment``, and the same values of the entities
those failures blamed) is passed over: the rest would fail again.  A Hanoi disc set down on
its peg at another heading is such a sample.

Assumptions (documented in the attachment API): the set of entities an action changes does
not depend on the sample it took, a failure's culprits are sufficient for it, and what a
state's search key leaves out does not change what can follow.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from tamp.backtracking.chain import Chain
from tamp.geometric import Failure, GeometricCalls, HybridState, Success, entity_values, search_key
from tamp.task import Operator


FIRST_BUDGET = 2  # costly failures per geometric action of the sequence, in the first search
# Attempts of any kind (memoised answers and stored explanations too) an episode may make per
# unit of its budget: cheap failures cost little each, but a long sequence whose failures
# blame early choices can enumerate the product of its samples through them.
ATTEMPTS_PER_BUDGET = 250
# An episode's budget grows with its sequence up to this many geometric actions: a deep
# depth-first path (the RA-L blocksworld's, 90 actions) would otherwise give each failing
# new action a budget for the whole path, though its culprits are mostly the last few.
BUDGETED_ACTIONS = 12


class InformedBacktracker:
    """Conflict-directed backjumping, with a budget per episode that grows between searches.

    An episode on a sequence that cannot work symbolically well (a hand left in the way, an
    arm that cannot reach) may have to try every combination of samples before it gives up,
    while another action would have worked at once.  So an episode stops after ``budget``
    costly failures (failed calls of checkers that do not defer, and failed deferred parts)
    per geometric action of its sequence (at most BUDGETED_ACTIONS of them), or after
    ATTEMPTS_PER_BUDGET times that many attempts
    of any kind, and the search goes on with other actions.  If the
    search then ends without a plan and some episode was cut, it runs again with twice the
    budget, reusing every memoised answer; a search in which no episode was cut has the exact
    verdict.  The first budget is small (2): with the checkers' value ordering an episode that
    can work seldom needs more, and one that cannot (the other hand in the way, which only
    another action moves) costs IK failures at ~10 ms each until it is cut.
    """

    name = "informed"
    memoise = True
    orders_values = True  # tries a checker's samples in its preferred order (see AttachmentPackage.preference)

    def __init__(self, budget: int | None = FIRST_BUDGET) -> None:
        self.budget = budget
        self.cut = False  # an episode stopped at its budget during this search

    def backtrack(self, space, parent: HybridState, operator: Operator, symbolic: int) -> HybridState | None:
        return self._run(space, Chain.for_action(parent, space.spec_of, operator, symbolic))

    def fix_goal(self, space, state: HybridState) -> HybridState | None:
        return self._run(space, Chain.for_goal(state, space.spec_of, space.goal_geometry))

    def deepen(self) -> bool:
        """Before another search: whether one can change the verdict (an episode was cut)."""
        if not self.cut:
            return False
        self.cut = False
        self.budget = None if self.budget is None else 2 * self.budget
        return True

    def _run(self, space, chain: Chain) -> HybridState | None:
        budget = None if self.budget is None else self.budget * min(len(chain.geometric()), BUDGETED_ACTIONS)
        episode = Episode(space.calls, chain, budget)
        result = episode.run()
        if episode.cut:
            self.cut = True
            space.calls.statistics.episodes_cut += 1
        return result


Changes = dict[str, frozenset[str] | None]  # entity -> entities its new value reads (None: anything)


class Episode:
    """One run of conflict-directed backjumping over one chain."""

    def __init__(self, calls: GeometricCalls, chain: Chain, budget: int | None = None) -> None:
        self.calls = calls
        self.chain = chain
        self.budget = budget
        self.cut = False
        self.costly_at_start = calls.statistics.costly_failures
        self.attempts = 0  # samples tried by `_try_values`, answered from the memo or not
        self.geometric = chain.geometric()
        self.is_geometric = set(self.geometric)
        self.conflicts: dict[int, set[int]] = {k: set() for k in self.geometric}
        self.tried: dict[int, set[int]] = {k: set() for k in self.geometric}
        self.kept: dict[int, int] = {}  # the sample that last worked for a position: tried first
        # The entities the failures at a position (and those merged into it) blamed; None
        # once one failure could not say.
        self.blamed: dict[int, set[str] | None] = {k: set() for k in self.geometric}
        # Where a position's earlier samples led when the rest of the chain failed from there:
        # the blamed entities, and the state's search key and those entities' values after it.
        # A sample that leads to the same again fails again (`_is_dead_end`).
        self.dead_ends: dict[int, list[tuple[tuple[str, ...], Any]]] = {k: [] for k in self.geometric}
        for k in self.geometric[:-1]:
            self.tried[k].add(chain.indices[k])
            self.kept[k] = chain.indices[k]
        # Positions whose witness has parts still to compute, with the state their last stage ran in
        # (None for the checker's own part, which may have seen a provisional state).
        self.pending: dict[int, tuple[Success, Any]] = {}
        self.settled: dict[int, tuple[int, Any]] = {}  # position -> (index, state) of its full witness
        self.first_changed = chain.last + 1
        self.declared = [spec.changes() for spec in chain.specs]
        # With every effect declared, provenance depends on the actions only, not on the samples.
        self.static = all(changes is not None for changes in self.declared[:-1])
        self.known: dict[tuple[str, int], frozenset[int]] = {}
        self.seen_changes: dict[int, tuple[Any, Any, Changes | None]] = {}  # k -> (before, after, changes)

    def run(self) -> HybridState | None:
        if len(self.geometric) < 2:
            return None
        self.calls.statistics.geometric_backtracks += 1
        current = self.chain.last
        while True:
            if self._try_values(current):
                failed, exhausted = self._extend(current)
                if failed is None:
                    return self.chain.rebuild(self.first_changed)
                current = failed
                if not exhausted:  # a deferred part failed: that position tries its next sample
                    if self._over_budget():  # settling is where the costly failures are
                        return None
                    continue
            conflict = self.conflicts[current]
            if not conflict:
                return None
            if self._over_budget():
                return None
            target = max(conflict)
            self.conflicts[target] |= conflict - {target}
            self._note_dead_end(target, self.blamed[current])
            if any(target < k < current for k in self.geometric):
                self.calls.statistics.backjumps += 1
            self._forget_after(target)
            current = target

    def _over_budget(self) -> bool:
        """Whether the episode has spent its budget (then it is cut).  Looked at after every
        jump and after every failed deferred part: a position whose samples pass their cheap
        tests and fail one after the other in settling can spend many times the budget
        before it runs out of samples (on the RA-L problem 4, 4526 costly failures where 17
        were allowed)."""
        if self.budget is not None and (
                self.calls.statistics.costly_failures - self.costly_at_start > self.budget
                or self.attempts > ATTEMPTS_PER_BUDGET * self.budget):
            self.cut = True
        return self.cut

    # --- moving along the chain -------------------------------------------------------------
    def _try_values(self, k: int) -> bool:
        """Give position k its next untried sample that passes its checks (deferred parts pending)."""
        chain = self.chain
        tried = self.tried[k]
        for index in self._order(k):
            tried.add(index)
            self.attempts += 1
            outcome = chain.attempt(self.calls, k, index, backtracking=True, complete=False)
            if isinstance(outcome, Success):
                chain.assign(self.calls, k, index, outcome)
                if self._is_dead_end(k):
                    continue  # it leads where an earlier sample led, and the rest of the chain failed from there
                self.kept[k] = index
                self._note_outcome(k, index, outcome, None)
                self.first_changed = min(self.first_changed, k)
                return True
            self.conflicts[k] |= self._explain(k, outcome)
        return False

    def _order(self, k: int):
        """The sample that worked last first, then the others in the checker's preferred order
        (sequence order without a preference)."""
        tried = self.tried[k]
        kept = self.kept.get(k)
        if kept is not None and kept not in tried:
            yield kept
        untried = [index for index in range(self.chain.resolution(k)) if index not in tried]
        if not (self.chain.ends_in_goal and k == self.chain.last):
            untried = self.calls.preferred(self.chain.specs[k], self.chain.before[k], untried)
        for index in untried:
            if index not in tried:
                yield index

    def _extend(self, k: int) -> tuple[int | None, bool]:
        """Descend after k, then settle the deferred parts: (None, _) when the whole chain holds.

        Otherwise the position that failed, and whether it has no sample left (True) or only
        its current sample failed in the settling pass (False).
        """
        chain = self.chain
        for position in range(k + 1, chain.last + 1):
            if position not in self.is_geometric:
                chain.replay(self.calls, position)
            elif not self._try_values(position):
                return position, True
        return self._settle(), False

    def _settle(self) -> int | None:
        """Run the costly parts, stage by stage, each in the state where its action really happens.

        A finish may leave a costlier stage still (the robot's paths after its IK and lines):
        each pass runs one stage of every pending part, oldest first, so that no position
        pays for a later stage before every position's earlier stages have passed.  Until the
        oldest pending action is finished, the states after it are provisional: its partial
        witness left some entities unsettled.  So every later action is checked again in its
        real state: a part is finished there, a plain check is repeated (both memoised), and
        a later stage computed in a state that has changed since starts again from the check.
        Returns the first position that fails (its sample is then used up), or None.
        """
        while self.pending:
            failed = self._settle_pass(min(_stage(success) for success, _ in self.pending.values()))
            if failed is not None:
                return failed
        return None

    def _settle_pass(self, stage: int) -> int | None:
        """Run the pending parts of stage ``stage`` (the lowest pending), oldest first."""
        chain = self.chain
        for k in range(min(self.pending), chain.last + 1):
            if k not in self.is_geometric:
                chain.replay(self.calls, k)
                continue
            index, state = chain.indices[k], chain.before[k]
            entry = self.pending.pop(k, None)
            if entry is not None and entry[1] is not None and entry[1] != state:
                entry = None  # its last stage ran in a state that has changed since
            if entry is not None:
                if _stage(entry[0]) > stage:  # a costlier stage: after every position's cheaper ones
                    self.pending[k] = entry
                    continue
                outcome = self.calls.complete(chain.specs[k], entry[0], state, k + 1, index, backtracking=True)
            elif self.settled.get(k) == (index, state):
                continue
            else:
                outcome = chain.attempt(self.calls, k, index, backtracking=True, complete=False)
                if isinstance(outcome, Success) and stage == 1:
                    outcome = self.calls.complete(chain.specs[k], outcome, state, k + 1, index, backtracking=True)
            if isinstance(outcome, Failure):
                self.conflicts[k] |= self._explain(k, outcome)
                self._forget_after(k)
                return k
            chain.assign(self.calls, k, index, outcome)
            self._note_outcome(k, index, outcome, state)
        return None

    def _note_outcome(self, k: int, index: int, outcome: Success, state: Any) -> None:
        """Position k's success: parts still pending (their last stage ran in ``state``), or settled."""
        if outcome.pending:
            self.pending[k] = (outcome, state)
            self.settled.pop(k, None)
        else:
            self.pending.pop(k, None)
            self.settled[k] = (index, self.chain.before[k])

    def _forget_after(self, k: int) -> None:
        """Positions after k start afresh: their samples are all untried again, their conflicts empty."""
        for position in self.geometric:
            if position > k:
                self.tried[position] = set()
                self.conflicts[position] = set()
                self.blamed[position] = set()
                self.dead_ends[position] = []
                self.pending.pop(position, None)
                self.settled.pop(position, None)

    # --- dead ends ----------------------------------------------------------------------------
    def _note_dead_end(self, target: int, blamed: set[str] | None) -> None:
        """The rest of the chain failed after ``target``'s current sample, for failures that
        blamed ``blamed``: remember where that sample led."""
        merged = self.blamed[target]
        self.blamed[target] = None if merged is None or blamed is None else merged | blamed
        if blamed is None:
            return
        names = tuple(sorted(blamed))
        key = self._outcome_key(target, names)
        if key is not None:
            self.dead_ends[target].append((names, key))

    def _is_dead_end(self, k: int) -> bool:
        """Whether position k's newly assigned sample leads where one of its dead ends did.

        The failures after it depend on the blamed entities' values (a failure's culprits
        decide it) and otherwise on the state as far as its search key tells it apart (what
        a package leaves out of the key does not change what can follow, the attachment
        API).  So a sample that leads to equal values of both fails again: the Hanoi disc
        put down at another heading about the same peg, with the arm left elsewhere.
        """
        return any(self._outcome_key(k, names) == key for names, key in self.dead_ends[k])

    def _outcome_key(self, k: int, names: tuple[str, ...]) -> Any:
        state = self.chain.before[k + 1]
        values = _entities(self.calls, state) if names else {}
        if values is None:
            return None
        return search_key(state), tuple(values.get(name) for name in names)

    # --- explanations -----------------------------------------------------------------------
    def _explain(self, k: int, failure: Failure) -> set[int]:
        """The earlier positions whose choices can change the outcome of this failure at k."""
        blamed = self.blamed[k]
        self.blamed[k] = None if blamed is None or failure.culprits is None else blamed | failure.culprits
        if failure.culprits is None:
            return {p for p in self.geometric if p < k}
        found: set[int] = set()
        for entity in failure.culprits:
            found |= self._provenance(entity, k)
        return found

    def _provenance(self, entity: str, k: int) -> frozenset[int]:
        """The positions before k whose choices can change ``entity``'s value in the state before k."""
        if not self.static:
            return frozenset(self._trace_provenance(entity, k))
        key = (entity, k)
        found = self.known.get(key)
        if found is None:
            found = self.known[key] = frozenset(self._trace_provenance(entity, k))
        return found

    def _trace_provenance(self, entity: str, k: int) -> set[int]:
        for position in range(k - 1, -1, -1):
            changes = self._changes(position)
            own = {position} if position in self.is_geometric else set()
            if changes is None:  # may have changed anything, computed from anything
                return own | {p for p in self.geometric if p < position}
            if entity not in changes:
                continue
            reads = changes[entity]
            if reads is None:
                return own | {p for p in self.geometric if p < position}
            for read in reads:
                own |= self._provenance(read, position)
            return own
        return set()

    def _changes(self, k: int) -> Changes | None:
        """What step k's effects change: declared, else seen in the entities (each new value
        reading what the effects' ``reads`` say, anything without), else unknown (None)."""
        declared = self.declared[k]
        if declared is not None:
            return declared
        # Provenance asks this for every culprit of every failure, while the states around k
        # seldom change: the answer is kept until one of them does.
        states = self.chain.before[k], self.chain.before[k + 1]
        seen = self.seen_changes.get(k)
        if seen is not None and seen[0] is states[0] and seen[1] is states[1]:
            return seen[2]
        before, after = _entities(self.calls, states[0]), _entities(self.calls, states[1])
        changes = None if before is None or after is None else self.calls.seen_reads(
            self.chain.specs[k], states[0], states[1],
            frozenset(name for name in set(before) | set(after) if before.get(name) != after.get(name)))
        self.seen_changes[k] = (states[0], states[1], changes)
        return changes


def _stage(success: Success) -> int:
    """The stage of a success's cheapest pending part."""
    return min(part.stage for part in success.pending)


def _entities(calls: GeometricCalls, geometry: Any) -> Mapping[str, Any] | None:
    return calls.memo.entities(geometry) if calls.memo is not None else entity_values(geometry)
