"""Depth-first search: always extend the newest partial plan, best heuristic value first.

This is the progressive, JSHOP2-like behaviour of the seed paper: the planner commits to a
sequence and backtracks (symbolically) only when the newest state has no untried
successor.  States seen before anywhere are not entered again, so the search ends on a
finite space; the number of symbolic backtracks is counted.

With attachments, a successor that cannot be made may say why: its geometry blames other
objects (`HybridSpace.blamed_entities`).  When it was the most promising successor, the
search acts on those objects next (`_act_on_blamed`), which the heuristic alone would
put off when they already stand where the goal wants them.
"""

from __future__ import annotations

import math

from tamp.heuristics.base import Heuristic, notify
from tamp.search.base import SOLVED, UNSOLVABLE, Deadline, SearchResult, SearchStatistics, Space, trace_back


def search(space: Space, heuristic: Heuristic, deadline: Deadline, stats: SearchStatistics) -> SearchResult:
    initial = space.initial()
    start_key = space.key(initial)
    parents = {start_key: (None, None, initial)}
    if space.is_goal(initial):
        return SearchResult(SOLVED, [], [initial], stats)
    # Each frame: (key, state, its untried successors best first, whether it put its
    # symbolic state on the path: a branch from an ancestor (below) does not).
    stack = [(start_key, initial, _ordered(space, heuristic, initial, stats), True)]
    # Symbolic states on the current path: a hybrid state may differ from one of them only in
    # geometry, and going round such a cycle never helps (geometric backtracking revisits
    # geometric choices along the path instead).
    track_path = not getattr(space, "key_is_symbolic", False)  # classical: the closed set suffices
    # A space may say what a failure to realise a successor blamed (`HybridSpace.blamed_entities`).
    blame = getattr(space, "blamed_entities", None)
    branched: set[tuple] = set()  # (ancestor key, operator index) already tried as a branch
    on_path = {space.symbolic(initial)}
    path_symbolic = [space.symbolic(initial)]
    while stack:
        deadline.check()
        key, state, pending, _ = stack[-1]
        pushed = False
        while pending and not pushed:
            operator, symbolic, h = pending.pop(0)
            if operator is None:  # the actions on what a failure blamed were tried here: now an ancestor's
                pushed = _branch_from_ancestor(space, heuristic, stack, symbolic, branched, stats)
                continue
            if track_path and symbolic in on_path:
                continue
            child = space.realize(state, operator, symbolic)
            if child is None:
                stats.unrealized += 1
                # Only a failure of the most promising successor (strictly better than every
                # untried one) redirects the search: a failed move that others could replace
                # (another spot, another object) does not.
                if blame is not None and all(h < other for _, _, other in pending):
                    blamed = blame(state, operator)
                    if blamed:
                        pushed = _act_on_blamed(space, heuristic, stack, blamed, branched, stats)
                continue
            stats.generations += 1
            child_key = space.key(child)
            if child_key in parents:
                continue
            parents[child_key] = (key, operator, child)
            if space.is_goal(child):
                plan, path = trace_back(child_key, parents, space)
                return SearchResult(SOLVED, plan, path, stats)
            stack.append((child_key, child, _ordered(space, heuristic, child, stats), True))
            if track_path:
                on_path.add(space.symbolic(child))
                path_symbolic.append(space.symbolic(child))
            pushed = True
        if not pushed:
            _, _, _, entered = stack.pop()
            if track_path and entered:
                on_path.discard(path_symbolic.pop())
            if stack:
                stats.backtracks += 1
    return SearchResult(UNSOLVABLE, statistics=stats)


def _act_on_blamed(space: Space, heuristic: Heuristic, stack: list, blamed: frozenset[str], branched: set[tuple],
                   stats: SearchStatistics) -> bool:
    """After a successor of the newest state could not be made, blaming other objects (an
    object in the way of the one to take, objects beside the spot to put it on): its
    untried successors that act on them go first, and after them a marker (operator None)
    that, when reached, branches from an ancestor.  If it has none (what the newest state
    holds must be put down before anything else moves), the branch comes at once.  Why:
    the heuristic sees only the symbolic goal, and moving an object that already stands
    where the goal wants it looks like a step back (non-monotonic problems).  True when a
    branch was pushed."""
    _, state, pending, _ = stack[-1]
    acting = [item[0] is not None and space.acts_on(state, item[0], blamed) for item in pending]
    if not any(acting):
        return _branch_from_ancestor(space, heuristic, stack, blamed, branched, stats)
    pending[:] = ([item for item, acts in zip(pending, acting) if acts] + [(None, blamed, math.inf)]
                  + [item for item, acts in zip(pending, acting) if not acts])
    return False


def _branch_from_ancestor(space: Space, heuristic: Heuristic, stack: list, blamed: frozenset[str],
                          branched: set[tuple], stats: SearchStatistics) -> bool:
    """The newest state on the path below the newest one where some action acts on the
    blamed objects gets a branch with those actions, on top of the stack: the states in
    between keep their untried successors for later, so the search stays complete.  Each
    (state, action) is branched on once."""
    for ancestor_key, ancestor, _, _ in reversed(stack[:-1]):
        acting = [(operator, symbolic) for operator, symbolic in space.candidates(ancestor)
                  if (ancestor_key, operator.index) not in branched and space.acts_on(ancestor, operator, blamed)]
        if acting:
            branched.update((ancestor_key, operator.index) for operator, _ in acting)
            stack.append((ancestor_key, ancestor, _ranked(space, heuristic, ancestor, acting, stats), False))
            return True
    return False


def _ordered(space: Space, heuristic: Heuristic, state, stats: SearchStatistics) -> list:
    """The candidate successors of ``state`` with their heuristic values, lowest first,
    dead ends dropped."""
    stats.expansions += 1
    return _ranked(space, heuristic, state, space.candidates(state), stats)


def _ranked(space: Space, heuristic: Heuristic, state, candidates, stats: SearchStatistics) -> list:
    ranked = []
    for position, (operator, symbolic) in enumerate(candidates):
        notify(heuristic, space.symbolic(state), symbolic)
        h, _ = heuristic(symbolic)
        stats.evaluations += 1
        if h == math.inf:
            stats.dead_ends += 1
            continue
        ranked.append((h, position, operator, symbolic))
    ranked.sort(key=lambda item: (item[0], item[1]))
    return [(operator, symbolic, h) for h, _, operator, symbolic in ranked]
