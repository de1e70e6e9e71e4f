"""Write a small domain and a problem that is large in one way, to measure loading.

Two shapes, because they stress different stages:

* ``init`` (the default): a corridor domain whose problem has ``--facts`` facts in ``:init``
  (200 000 facts is about 5 MB).  Reading, parsing and the translator's handling of the
  initial state dominate; grounding is small because few actions are reachable.
* ``wide``: an action with four parameters over ``--objects`` objects, all of them
  connected, so that grounding meets objects**4 candidate actions.

Nothing here is committed data: tests and measurements generate what they need::

    python scripts/make_large_problem.py /tmp/large --facts 200000
    tamp solve /tmp/large/domain.pddl /tmp/large/problem.pddl --time-limit 5
"""

from __future__ import annotations

import argparse
from pathlib import Path

INIT_DOMAIN = """\
(define (domain corridor)
  (:requirements :strips :typing)
  (:types room)
  (:predicates (at ?r - room) (door ?a ?b - room) (visited ?r - room))
  (:action walk
    :parameters (?a ?b - room)
    :precondition (and (at ?a) (door ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (visited ?b))))
"""

WIDE_DOMAIN = """\
(define (domain relay)
  (:requirements :strips :typing)
  (:types node)
  (:predicates (link ?a ?b - node) (has ?n - node) (done ?a ?b ?c ?d - node))
  (:action relay
    :parameters (?a ?b ?c ?d - node)
    :precondition (and (has ?a) (link ?a ?b) (link ?b ?c) (link ?c ?d))
    :effect (and (has ?d) (done ?a ?b ?c ?d))))
"""


def init_problem(facts: int) -> str:
    """A problem with ``facts`` door facts (and one ``at``) among about sqrt(facts) rooms."""
    rooms = max(2, int(facts ** 0.5) + 1)
    lines = ["(define (problem corridor-large)", "  (:domain corridor)", "  (:objects"]
    lines += [" ".join(f"r{k}" for k in range(start, min(rooms, start + 20)))
              for start in range(0, rooms, 20)]
    lines += ["   - room)", "  (:init (at r0)"]
    written = 0
    for a in range(rooms):
        for b in range(rooms):
            if written == facts:
                break
            if a != b:
                lines.append(f"    (door r{a} r{b})")
                written += 1
    lines += ["  )", f"  (:goal (visited r{rooms - 1})))", ""]
    return "\n".join(lines)


def wide_problem(objects: int) -> str:
    """``objects`` nodes, every ordered pair linked; the goal is one particular relay."""
    names = [f"n{k}" for k in range(objects)]
    links = [f"(link {a} {b})" for a in names for b in names if a != b]
    return "\n".join(["(define (problem relay-wide)", "  (:domain relay)",
                      f"  (:objects {' '.join(names)} - node)",
                      "  (:init (has n0)", *(f"    {link}" for link in links), "  )",
                      f"  (:goal (done n0 n1 n2 n{objects - 1})))", ""])


def write(folder: Path, shape: str = "init", facts: int = 200_000, objects: int = 25) -> tuple[Path, Path]:
    """Write ``domain.pddl`` and ``problem.pddl`` into ``folder``; return their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    domain, problem = folder / "domain.pddl", folder / "problem.pddl"
    if shape == "init":
        domain.write_text(INIT_DOMAIN)
        problem.write_text(init_problem(facts))
    elif shape == "wide":
        domain.write_text(WIDE_DOMAIN)
        problem.write_text(wide_problem(objects))
    else:
        raise ValueError(f"unknown shape {shape!r}")
    return domain, problem


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--shape", choices=("init", "wide"), default="init")
    parser.add_argument("--facts", type=int, default=200_000, help="facts in :init (shape init)")
    parser.add_argument("--objects", type=int, default=25, help="objects (shape wide)")
    arguments = parser.parse_args()
    for path in write(arguments.folder, arguments.shape, arguments.facts, arguments.objects):
        print(f"{path} ({path.stat().st_size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
