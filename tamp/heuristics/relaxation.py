"""Delete-relaxation heuristics: hmax, hadd and hFF over unary operators.

Every operator (and each of its conditional effects) becomes one relaxed operator.  An
evaluation is a generalised Dijkstra over facts (with a bucket queue) with a counter of
unreached preconditions per relaxed operator, as in Fast Downward's relaxation heuristics;
it stops as soon as every goal fact has its final cost.  Arrays are flat Python lists
copied from templates, which is the cheapest reset Python has.  Negative preconditions and
negative goals are ignored by the relaxation.

An evaluation is most of a search's time (on depot, 85 % of it), so the loop is written
for CPython: an operator's two counters share one integer (`_Relaxation._costs`), the
state's own facts are read in bulk by integer arithmetic (`_FirstLevel`), and a task with
thousands of operators is explored by numpy, level by level (``vectorized``).  All three
give the costs and supporters of the plain loop, ties included (tests/test_relaxation.py
checks them against a heap-based Dijkstra).
"""

from __future__ import annotations

import math

from tamp.task import Operator, Task, bits

INF = math.inf

# From this many relaxed operators on, hadd and hFF explore with numpy (``vectorized``), if
# no operator costs 0.  Measured on 2026-12-25 (scripts/relaxation_speed.py, time per
# state): numpy took 3 times as long on depot p05's 858 operators, 2.5 times on visitall
# problem30's 3 500 (many levels), 1.1 times on satellite p10's 1 900; a fifth on tidybot
# p02's 30 000.
VECTORIZED_MIN_OPERATORS = 5000
# The first level of the exploration is done in bulk (`_FirstLevel`) when its byte
# vectors, one per much-watched fact over the relaxed operators, take at most this many bytes.
FIRST_LEVEL_MAX_BYTES = 32 << 20


class _Relaxation:
    admissible = False
    name = "relaxation"
    combine_max = False

    def __init__(self, task: Task) -> None:
        self.task = task
        self.num_facts = len(task.facts)
        # One relaxed operator per operator and per conditional effect: its preconditions,
        # the facts it adds, its cost and the operator it comes from.  Keeping the added
        # facts together (rather than one unary operator per fact) counts preconditions once.
        pre_lists: list[tuple[int, ...]] = []
        add_lists: list[tuple[int, ...]] = []
        op_costs: list[int] = []
        owners: list[int] = []
        # 1 for the relaxed operators of conditional effects (their preconditions include
        # the effect's conditions): hFF's preferred operators test them whatever holds.
        self.conditional = bytearray()
        for operator in task.operators:
            if operator.add_facts:
                pre_lists.append(operator.pre_facts)
                add_lists.append(operator.add_facts)
                op_costs.append(operator.cost)
                owners.append(operator.index)
                self.conditional.append(0)
            for conditional in operator.conditional:
                if conditional.add_facts:
                    pre_lists.append(tuple(sorted(set(operator.pre_facts) | set(conditional.pre_facts))))
                    add_lists.append(conditional.add_facts)
                    op_costs.append(operator.cost)
                    owners.append(operator.index)
                    self.conditional.append(1)
        self.pre_lists = pre_lists
        self.operator_costs = [operator.cost for operator in task.operators]
        self.add_lists = add_lists
        self.op_costs = op_costs
        self.owners = owners
        self.pre_counts = [len(pre) for pre in pre_lists]
        # The exploration's counters (`_costs`): unreached preconditions in the low bits.
        self.shift = max(self.pre_counts, default=0).bit_length()
        self.low_mask = (1 << self.shift) - 1
        self.counters = self.pre_counts[:]
        self.watchers: list[list[int]] = [[] for _ in range(self.num_facts)]
        for relaxed, pre in enumerate(pre_lists):
            for fact in pre:
                self.watchers[fact].append(relaxed)
        self.free_operators = [r for r, pre in enumerate(pre_lists) if not pre]
        self.goal_facts = task.goal_facts
        self.is_goal_fact = bytearray(self.num_facts)
        for fact in task.goal_facts:
            self.is_goal_fact[fact] = 1
        self.infinite_costs = [INF] * self.num_facts
        self.no_supporters = [-1] * self.num_facts
        self.vectorized = None
        if not self.combine_max and len(pre_lists) >= VECTORIZED_MIN_OPERATORS and min(op_costs) > 0:
            from tamp.heuristics import vectorized  # numpy: only for large tasks

            if vectorized.worth_it(pre_lists, add_lists):
                self.vectorized = vectorized.VectorizedAdditive(self.num_facts, pre_lists, add_lists, op_costs,
                                                                self.watchers)
                self.free_effects = [(effect, op_costs[r], r) for r in self.free_operators
                                     for effect in add_lists[r]]
        self.first_level = None
        if (self.vectorized is None and max(self.pre_counts, default=0) < 256
                and _FirstLevel.size(self.num_facts, self.watchers, len(pre_lists)) <= FIRST_LEVEL_MAX_BYTES):
            self.first_level = _FirstLevel(self.pre_counts, self.watchers)

    def explore(self, state: int, goal_facts: tuple[int, ...] | None = None) -> tuple[list[float], list[int], list[int]]:
        """Relaxed costs of facts, their best supporting relaxed operators, and the true facts
        (until the task's goal facts, or `goal_facts`, have their final costs)."""
        if goal_facts is None:
            goal_facts, is_goal_fact = self.goal_facts, self.is_goal_fact
        else:
            is_goal_fact = bytearray(self.num_facts)
            for fact in goal_facts:
                is_goal_fact[fact] = 1
        if self.vectorized is not None:
            return self._explore_vectorized(state, goal_facts)
        cost = self.infinite_costs[:]
        supporter = self.no_supporters[:]
        add_lists, op_costs = self.add_lists, self.op_costs
        true_facts = bits(state)
        # A bucket queue: costs are integers, and first-in first-out order within a cost
        # decides between supporters of equal cost (as in Fast Downward), which matters for
        # the relaxed plans hFF reads off.
        for fact in true_facts:
            cost[fact] = 0
        # The true facts are read in bulk (`_FirstLevel`), or else they open the first bucket.
        in_bulk = self.first_level is not None
        buckets: dict[int, list[int]] = {} if in_bulk else {0: list(true_facts)}
        for relaxed in self.free_operators:
            new_cost = op_costs[relaxed]
            for effect in add_lists[relaxed]:
                if new_cost < cost[effect]:
                    cost[effect] = new_cost
                    supporter[effect] = relaxed
                    buckets.setdefault(new_cost, []).append(effect)
        self._costs(cost, supporter, buckets, goal_facts, is_goal_fact, true_facts if in_bulk else None)
        for fact in goal_facts:
            is_goal_fact[fact] = 1
        return cost, supporter, true_facts

    def _explore_vectorized(self, state: int, goal_facts: tuple[int, ...]
                            ) -> tuple[list[float], list[int], list[int]]:
        """`explore` of a large task, with numpy: the same costs and supporters."""
        from tamp.heuristics.vectorized import UNREACHED

        true_facts = bits(state)
        costs, supporters = self.vectorized.explore(true_facts, self.free_effects, goal_facts)
        cost = costs.tolist()
        for fact in (costs >= UNREACHED).nonzero()[0].tolist():
            cost[fact] = INF
        return cost, supporters.tolist(), true_facts

    def _costs(self, cost: list[float], supporter: list[int], buckets: dict[int, list[int]],
               goal_facts: tuple[int, ...], is_goal_fact: bytearray, true_facts: list[int] | None) -> None:
        """The Dijkstra of hadd (or hmax), in place.  The inner loop is most of a search's
        time, so an operator's two counters share one integer: the sum of its preconditions'
        costs above `shift` bits and the number of preconditions not reached yet below them
        (`counters`), and reaching a precondition at cost `level` is one addition of
        ``(level << shift) - 1``; the operator fires when the low bits become 0.  hmax only
        counts (its maximum is the level of the last precondition, read last).

        With `true_facts`, the state's facts are not in `buckets`: they are read here in bulk
        first (`_FirstLevel`), and the operators they complete fire in the order the loop
        would have fired them."""
        shift, low = self.shift, self.low_mask
        combine_max = self.combine_max
        watchers, add_lists, op_costs = self.watchers, self.add_lists, self.op_costs
        goals_left = len(goal_facts)  # distinct facts: the task's goal, or a heuristic's targets
        if true_facts is None:
            counters = self.counters[:]
        else:
            for fact in true_facts:
                if is_goal_fact[fact]:
                    goals_left -= 1
                    is_goal_fact[fact] = 0
            if not goals_left:
                return
            counters, fired = self.first_level.read(true_facts)
            for relaxed in fired:  # as below, at level 0
                new_cost = op_costs[relaxed]
                for effect in add_lists[relaxed]:
                    if new_cost < cost[effect]:
                        cost[effect] = new_cost
                        supporter[effect] = relaxed
                        target = buckets.get(new_cost)
                        if target is None:
                            buckets[new_cost] = [effect]
                        else:
                            target.append(effect)
        while buckets and goals_left:
            level = min(buckets)
            bucket = buckets.pop(level)
            step, offset = (-1, level) if combine_max else ((level << shift) - 1, 0)
            for fact in bucket:  # the bucket may grow (zero-cost operators) while it is read
                if cost[fact] != level:
                    continue  # a stale entry: the fact was reached more cheaply
                if is_goal_fact[fact]:
                    goals_left -= 1
                    if not goals_left:
                        return
                    is_goal_fact[fact] = 0  # count each goal fact once; restored by explore
                for relaxed in watchers[fact]:
                    value = counters[relaxed] + step
                    counters[relaxed] = value
                    if value & low:
                        continue
                    new_cost = (value >> shift) + offset + op_costs[relaxed]
                    for effect in add_lists[relaxed]:
                        if new_cost < cost[effect]:
                            cost[effect] = new_cost
                            supporter[effect] = relaxed
                            if new_cost == level:
                                bucket.append(effect)
                            else:
                                target = buckets.get(new_cost)
                                if target is None:
                                    buckets[new_cost] = [effect]
                                else:
                                    target.append(effect)

    def goal_value(self, cost: list[float]) -> float:
        if self.combine_max:
            return float(max((cost[f] for f in self.goal_facts), default=0))
        return float(sum(cost[f] for f in self.goal_facts))

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        cost, _, _ = self.explore(state)
        return self.goal_value(cost), None


class MaxHeuristic(_Relaxation):
    name = "hmax"
    admissible = True
    combine_max = True


class AdditiveHeuristic(_Relaxation):
    name = "hadd"


class FFHeuristic(_Relaxation):
    """hFF: the cost of a relaxed plan read off hadd's best supporters.

    Its preferred operators are the relaxed plan's operators that apply in the state.
    """

    name = "hff"

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        return self.towards(state, self.goal_facts)

    def towards(self, state: int, goal_facts: tuple[int, ...]) -> tuple[float, list[Operator] | None]:
        """The relaxed plan's cost from `state` to `goal_facts`, and its applicable operators."""
        cost, supporter, true_facts = self.explore(state, goal_facts if goal_facts is not self.goal_facts else None)
        for fact in goal_facts:
            if cost[fact] == INF:
                return INF, None
        is_true = bytearray(self.num_facts)
        for fact in true_facts:
            is_true[fact] = 1
        # The relaxed plan: the supporters of the goal facts not true, then of their
        # preconditions not true, and so on.  A relaxed operator is expanded once, however
        # many of its facts the plan needs.  Its operator applies only if its preconditions
        # hold, so only those whose relaxed operator's do (or whose relaxed operator is a
        # conditional effect's, with the effect's conditions among them) are tested.
        marked = bytearray(self.num_facts)
        expanded = bytearray(len(self.pre_lists))
        conditional = self.conditional
        chosen: set[int] = set()
        candidates: set[int] = set()
        stack = [f for f in goal_facts if not is_true[f]]
        pre_lists, owners = self.pre_lists, self.owners
        while stack:
            fact = stack.pop()
            if marked[fact]:
                continue
            marked[fact] = 1
            relaxed = supporter[fact]
            if expanded[relaxed]:
                continue
            expanded[relaxed] = 1
            owner = owners[relaxed]
            chosen.add(owner)
            holds = True
            for pre in pre_lists[relaxed]:
                if not is_true[pre]:
                    holds = False
                    if not marked[pre]:
                        stack.append(pre)
            if holds or conditional[relaxed]:
                candidates.add(owner)
        operators = self.task.operators
        value = sum(map(self.operator_costs.__getitem__, chosen))
        preferred = [operators[index] for index in sorted(candidates) if operators[index].applicable(state)]
        return float(value), preferred


class FFWithoutPreferredHeuristic(FFHeuristic):
    """hFF's value alone, no preferred operators: what they bring, measured against hff
    (scripts/preferred_operators.py)."""

    name = "hff-nopref"

    def __call__(self, state: int) -> tuple[float, list[Operator] | None]:
        value, _ = self.towards(state, self.goal_facts)
        return value, None


class _FirstLevel:
    """The exploration's first level, the state's own facts, read in bulk.

    Reading a true fact only counts down its watching operators' unreached preconditions
    (its cost, 0, adds nothing): in the loop that is about half of an evaluation's
    (fact, operator) steps on depot.  Here the counters of all operators are the bytes of
    one integer, and a fact watched by many operators has the integer of its watchers'
    bytes (one per precondition), so reading it is one subtraction, done by CPython on the
    whole integer.  That costs about a nanosecond per 4 operators of the task, so a fact
    with few watchers is read as in the loop, on the counters taken out of the integer
    (`HEAVY_SHARE`; on visitall, whose visited cells are true and watched by nothing,
    subtracting for every true fact was slower than the loop).  The operators whose
    counter reaches 0 are the ones the loop fires at level 0, in the order it fires them:
    by their last precondition in fact order (the order the true facts are read), then by
    index.  An operator without preconditions is never watched and fires before
    (`explore`); its byte stays at 1, never 0.
    """

    # A fact is read by subtraction when it has at least this share of the operators as
    # watchers (and at least 4): below, the loop's ~50 ns per watcher is cheaper.
    HEAVY_SHARE = 1 / 160

    def __init__(self, pre_counts: list[int], watchers: list[list[int]]) -> None:
        count = len(pre_counts)
        self.count = count
        self.watchers = watchers
        self.start = int.from_bytes(bytes(max(1, n) for n in pre_counts), "little")
        heavy = max(4, int(count * self.HEAVY_SHARE))
        self.vectors: list[int | None] = []
        last = [-1] * count
        for fact, watching in enumerate(watchers):
            for relaxed in watching:
                last[relaxed] = fact
            if len(watching) < heavy:
                self.vectors.append(None)
                continue
            vector = bytearray(count)
            for relaxed in watching:
                vector[relaxed] += 1
            self.vectors.append(int.from_bytes(vector, "little"))
        self.firing_key = [fact * count + relaxed for relaxed, fact in enumerate(last)]

    @staticmethod
    def size(num_facts: int, watchers: list[list[int]], count: int) -> int:
        """The bytes the vectors of the heavy facts take."""
        heavy = max(4, int(count * _FirstLevel.HEAVY_SHARE))
        return count * sum(1 for watching in watchers if len(watching) >= heavy)

    def read(self, true_facts: list[int]) -> tuple[list[int], list[int]]:
        """The counters after reading `true_facts`, and the operators that fired, in order."""
        value = self.start
        vectors = self.vectors
        light = []
        for fact in true_facts:
            vector = vectors[fact]
            if vector is None:
                light.append(fact)
            else:
                value -= vector
        raw = value.to_bytes(self.count, "little")
        fired = []
        position = raw.find(0)
        while position >= 0:
            fired.append(position)
            position = raw.find(0, position + 1)
        counters = list(raw)
        watchers = self.watchers
        for fact in light:
            for relaxed in watchers[fact]:
                left = counters[relaxed] - 1
                counters[relaxed] = left
                if not left:
                    fired.append(relaxed)
        fired.sort(key=self.firing_key.__getitem__)
        return counters, fired
