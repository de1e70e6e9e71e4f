; can-place has three parameters here (entry and predicate agree), but the attachment
; trays.can-place takes two arguments.
(define (domain trays)
  (:requirements :strips :typing)
  (:types disc tray side)
  (:predicates
    (free ?d - disc)
    (in ?d - disc ?t - tray)
    (can-place ?d - disc ?t - tray ?s - side)
    (is-placed ?d - disc ?t - tray))
  (:modules
    (can-place ?d - disc ?t - tray ?s - side conditionchecker trays.can-place)
    (is-placed ?d - disc ?t - tray effect trays.is-placed))
  (:action place
    :parameters (?d - disc ?t - tray ?s - side)
    :precondition (and (free ?d) (can-place ?d ?t ?s))
    :effect (and (not (free ?d)) (in ?d ?t) (is-placed ?d ?t))))
