"""Delete-relaxation heuristics: hmax, hadd and hFF over unary operators.

Every operator (and each of its conditional effects) becomes one unary operator per added
fact.  An evaluation is a generalised Dijkstra over facts with a counter of unreached
preconditions per unary operator, as in Fast Downward's relaxation heuristics; it stops as
soon as every goal fact has its final cost.  Arrays are flat Python lists copied from
templates, which is the cheapest reset Python has.  Negative preconditions and negative
goals are ignored by the relaxation.
"""

from __future__ import annotations

import heapq
import math

from tamp.task import Operator, Task, bits

INF = math.inf


class _Relaxation:
    admissible = False
    name = "relaxation"
    combine_max = False

    def __init__(self, task: Task) -> None:
        self.task = task
        self.num_facts = len(task.facts)
        pre_lists: list[tuple[int, ...]] = []
        effects: list[int] = []
        op_costs: list[int] = []
        owners: list[int] = []
        for operator in task.operators:
            for fact in operator.add_facts:
                pre_lists.append(operator.pre_facts)
                effects.append(fact)
                op_costs.append(operator.cost)
                owners.append(operator.index)
            for conditional in operator.conditional:
                pre = tuple(sorted(set(operator.pre_facts) | set(conditional.pre_facts)))
                for fact in conditional.add_facts:
                    pre_lists.append(pre)
                    effects.append(fact)
                    op_costs.append(operator.cost)
                    owners.append(operator.index)
        self.pre_lists = pre_lists
        self.effects = effects
        self.op_costs = op_costs
        self.owners = owners
        self.pre_counts = [len(pre) for pre in pre_lists]
        self.base_costs = [0] * len(pre_lists)
        self.watchers: list[list[int]] = [[] for _ in range(self.num_facts)]
        for unary, pre in enumerate(pre_lists):
            for fact in pre:
                self.watchers[fact].append(unary)
        self.free_unaries = [u for u, pre in enumerate(pre_lists) if not pre]
        self.goal_facts = task.goal_facts
        self.is_goal_fact = bytearray(self.num_facts)
        for fact in task.goal_facts:
            self.is_goal_fact[fact] = 1
        self.infinite_costs = [INF] * self.num_facts
        self.no_supporters = [-1] * self.num_facts

    def explore(self, state: int) -> tuple[list[float], list[int], list[int]]:
        """Relaxed costs of facts, their best supporting unary operators, and the true facts."""
        cost = self.infinite_costs[:]
        supporter = self.no_supporters[:]
        remaining = self.pre_counts[:]
        accumulated = self.base_costs[:]
        watchers, effects, op_costs = self.watchers, self.effects, self.op_costs
        is_goal_fact = self.is_goal_fact
        combine_max = self.combine_max
        true_facts = bits(state)
        heap: list[tuple[float, int]] = []
        for fact in true_facts:
            cost[fact] = 0
            heap.append((0, fact))
        for unary in self.free_unaries:
            effect = effects[unary]
            new_cost = op_costs[unary]
            if new_cost < cost[effect]:
                cost[effect] = new_cost
                supporter[effect] = unary
                heap.append((new_cost, effect))
        heapq.heapify(heap)
        goals_left = len(self.goal_facts)
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            fact_cost, fact = pop(heap)
            if fact_cost > cost[fact]:
                continue
            if is_goal_fact[fact]:
                goals_left -= 1
                if not goals_left:
                    break
                is_goal_fact[fact] = 0  # count each goal fact once; restored below
            for unary in watchers[fact]:
                if combine_max:
                    if fact_cost > accumulated[unary]:
                        accumulated[unary] = fact_cost
                else:
                    accumulated[unary] += fact_cost
                remaining[unary] -= 1
                if not remaining[unary]:
                    effect = effects[unary]
                    new_cost = accumulated[unary] + op_costs[unary]
                    if new_cost < cost[effect]:
                        cost[effect] = new_cost
                        supporter[effect] = unary
                        push(heap, (new_cost, effect))
        for fact in self.goal_facts:
            is_goal_fact[fact] = 1
        return cost, supporter, true_facts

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
        cost, supporter, true_facts = self.explore(state)
        goal_facts = self.goal_facts
        for fact in goal_facts:
            if cost[fact] == INF:
                return INF, None
        is_true = bytearray(self.num_facts)
        for fact in true_facts:
            is_true[fact] = 1
        marked = bytearray(self.num_facts)
        chosen: set[int] = set()
        stack = [f for f in goal_facts if not is_true[f]]
        pre_lists, owners = self.pre_lists, self.owners
        while stack:
            fact = stack.pop()
            if marked[fact]:
                continue
            marked[fact] = 1
            unary = supporter[fact]
            chosen.add(owners[unary])
            for pre in pre_lists[unary]:
                if not is_true[pre] and not marked[pre]:
                    stack.append(pre)
        operators = self.task.operators
        value = 0
        preferred = []
        for index in sorted(chosen):
            operator = operators[index]
            value += operator.cost
            if state & operator.pre == operator.pre and not state & operator.neg:
                preferred.append(operator)
        return float(value), preferred
