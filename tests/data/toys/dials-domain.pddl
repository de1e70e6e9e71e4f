(define (domain dials)
  (:requirements :strips :typing)
  (:types dial)
  (:predicates (loose ?d - dial) (tuned ?d - dial)
               (first-ok ?d - dial) (second-ok ?d - dial) (is-tuned ?d - dial))
  (:modules
    (first-ok ?d - dial conditionchecker dials.first-ok)
    (second-ok ?d - dial conditionchecker dials.second-ok)
    (is-tuned ?d - dial effect dials.is-tuned))
  (:action tune
    :parameters (?d - dial)
    :precondition (and (loose ?d) (first-ok ?d) (second-ok ?d))
    :effect (and (not (loose ?d)) (tuned ?d) (is-tuned ?d))))
