; Uses tests/data/attachments/counting_pkg.py (load it with --attachments).
(define (domain counting)
  (:requirements :strips :typing)
  (:types thing)
  (:predicates
    (here ?t - thing)
    (gone ?t - thing)
    (can-go ?t - thing)
    (is-gone ?t - thing))
  (:modules
    (can-go ?t - thing conditionchecker counting.can-go)
    (is-gone ?t - thing effect counting.is-gone))
  (:action go
    :parameters (?t - thing)
    :precondition (and (here ?t) (can-go ?t))
    :effect (and (not (here ?t)) (gone ?t) (is-gone ?t))))
