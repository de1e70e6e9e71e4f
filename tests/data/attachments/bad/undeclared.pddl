; can-place is bound in (:modules ...) but missing from :predicates.
(define (domain trays)
  (:requirements :strips :typing)
  (:types disc tray)
  (:predicates
    (free ?d - disc)
    (in ?d - disc ?t - tray)
    (is-placed ?d - disc ?t - tray))
  (:modules
    (can-place ?d - disc ?t - tray conditionchecker trays.can-place)
    (is-placed ?d - disc ?t - tray effect trays.is-placed))
  (:action place
    :parameters (?d - disc ?t - tray)
    :precondition (and (free ?d))
    :effect (and (not (free ?d)) (in ?d ?t) (is-placed ?d ?t))))
