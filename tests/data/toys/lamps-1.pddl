(define (problem lamps-1) (:domain lamps)
  (:objects l1 - lamp)
  (:init (boxed l1))
  (:goal (and (standing l1) (lit l1))))
