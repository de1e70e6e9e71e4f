; A Python path whose module cannot be imported.
(define (domain trays)
  (:requirements :strips :typing)
  (:types disc tray)
  (:predicates
    (free ?d - disc)
    (in ?d - disc ?t - tray)
    (can-place ?d - disc ?t - tray)
    (is-placed ?d - disc ?t - tray))
  (:modules
    (can-place ?d - disc ?t - tray conditionchecker no_such_module_for_tamp:can_place)
    (is-placed ?d - disc ?t - tray effect trays.is-placed))
  (:action place
    :parameters (?d - disc ?t - tray)
    :precondition (and (free ?d) (can-place ?d ?t))
    :effect (and (not (free ?d)) (in ?d ?t) (is-placed ?d ?t))))
