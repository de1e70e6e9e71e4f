; The alarm is off.  Optimum 1 (leave); unsolvable if the imply were read as a conjunction.
(define (problem vault-quiet)
  (:domain vault)
  (:init (inside))
  (:goal (outside)))
