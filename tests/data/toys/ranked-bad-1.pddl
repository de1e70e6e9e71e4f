(define (problem ranked-bad-1) (:domain ranked-bad)
  (:objects l1 - lamp)
  (:init (boxed l1))
  (:goal (standing l1)))
