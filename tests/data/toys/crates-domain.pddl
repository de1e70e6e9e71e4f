; One hand, crates on spots; the toy package `crates` (toys.py) decides whether a crate
; can be picked from its spot or dropped on one (a crate on the spot's guard blocks it).
(define (domain crates)
  (:requirements :strips :typing)
  (:types crate spot)
  (:predicates (at ?c - crate ?s - spot) (holding ?c - crate) (hand-empty)
               (can-pick ?c - crate) (is-picked ?c - crate)
               (can-drop ?c - crate ?s - spot) (is-dropped ?c - crate ?s - spot))
  (:modules
    (can-pick ?c - crate conditionchecker crates.can-pick)
    (is-picked ?c - crate effect crates.is-picked)
    (can-drop ?c - crate ?s - spot conditionchecker crates.can-drop)
    (is-dropped ?c - crate ?s - spot effect crates.is-dropped))
  (:action pick
    :parameters (?c - crate ?s - spot)
    :precondition (and (at ?c ?s) (hand-empty) (can-pick ?c))
    :effect (and (holding ?c) (not (at ?c ?s)) (not (hand-empty)) (is-picked ?c)))
  (:action drop
    :parameters (?c - crate ?s - spot)
    :precondition (and (holding ?c) (can-drop ?c ?s))
    :effect (and (at ?c ?s) (hand-empty) (not (holding ?c)) (is-dropped ?c ?s))))
