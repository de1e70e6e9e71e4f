; The effect applier is-placed is used in a precondition.
(define (domain trays)
  (:requirements :strips :typing)
  (:types disc tray)
  (:predicates
    (free ?d - disc)
    (in ?d - disc ?t - tray)
    (can-place ?d - disc ?t - tray)
    (is-placed ?d - disc ?t - tray))
  (:modules
    (can-place ?d - disc ?t - tray conditionchecker trays.can-place)
    (is-placed ?d - disc ?t - tray effect trays.is-placed))
  (:action place
    :parameters (?d - disc ?t - tray)
    :precondition (and (free ?d) (is-placed ?d ?t))
    :effect (and (not (free ?d)) (in ?d ?t))))
