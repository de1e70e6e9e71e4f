; Boxes on shelves; where they start is observed by the package (tests/test_observers.py).
(define (domain shelves)
  (:requirements :strips :typing)
  (:types box shelf)
  (:predicates (on-shelf ?b - box ?s - shelf) (can-move ?b ?s) (is-moved ?b ?s))
  (:modules
    (on-shelf ?b - box ?s - shelf observer shelves.on-shelf)
    (can-move ?b ?s conditionchecker shelves.can-move)
    (is-moved ?b ?s effect shelves.is-moved))
  (:action move
    :parameters (?b - box ?from - shelf ?to - shelf)
    :precondition (and (on-shelf ?b ?from) (can-move ?b ?to))
    :effect (and (on-shelf ?b ?to) (not (on-shelf ?b ?from)) (is-moved ?b ?to))))
