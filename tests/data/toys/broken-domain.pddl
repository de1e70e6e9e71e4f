(define (domain broken)
  (:requirements :strips :typing)
  (:types thing)
  (:predicates (new ?t - thing) (old ?t - thing) (always ?t - thing) (as-list ?t - thing))
  (:modules
    (always ?t - thing conditionchecker broken.always)
    (as-list ?t - thing effect broken.as-list))
  (:action age
    :parameters (?t - thing)
    :precondition (and (new ?t) (always ?t))
    :effect (and (not (new ?t)) (old ?t) (as-list ?t))))
