; Uses tests/data/attachments/misbehaving_pkg.py (load it with --attachments; pick how it
; misbehaves with --option mode=MODE).
(define (domain misbehaving)
  (:requirements :strips :typing)
  (:types thing)
  (:predicates
    (here ?t - thing)
    (gone ?t - thing)
    (can-go ?t - thing)
    (is-gone ?t - thing))
  (:modules
    (can-go ?t - thing conditionchecker misbehaving.can-go)
    (is-gone ?t - thing effect misbehaving.is-gone))
  (:action go
    :parameters (?t - thing)
    :precondition (and (here ?t) (can-go ?t))
    :effect (and (not (here ?t)) (gone ?t) (is-gone ?t))))
