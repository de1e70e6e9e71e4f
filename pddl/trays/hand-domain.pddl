; Discs into trays with a hand: pick is purely symbolic (no external predicate), place is
; geometric.  A plan alternates pick and place, so geometric backtracking from a failed
; place must step over (and replay) the picks between the place actions.
(define (domain trays-hand)
  (:requirements :strips :typing)
  (:types disc tray)
  (:predicates
    (free ?d - disc)
    (holding ?d - disc)
    (hand-empty)
    (in ?d - disc ?t - tray)
    (can-place ?d - disc ?t - tray)   ; external: decided by the attachment
    (is-placed ?d - disc ?t - tray))  ; external: updates the geometric state
  (:modules
    (can-place ?d - disc ?t - tray conditionchecker trays.can-place)
    (is-placed ?d - disc ?t - tray effect trays.is-placed))
  (:action pick
    :parameters (?d - disc)
    :precondition (and (free ?d) (hand-empty))
    :effect (and (not (free ?d)) (not (hand-empty)) (holding ?d)))
  (:action place
    :parameters (?d - disc ?t - tray)
    :precondition (and (holding ?d) (can-place ?d ?t))
    :effect (and (not (holding ?d)) (hand-empty) (in ?d ?t) (is-placed ?d ?t))))
