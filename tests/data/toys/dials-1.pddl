(define (problem dials-1) (:domain dials)
  (:objects a - dial)
  (:init (loose a))
  (:goal (tuned a)))
