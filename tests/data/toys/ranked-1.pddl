(define (problem ranked-1) (:domain ranked)
  (:objects l1 - lamp)
  (:init (boxed l1))
  (:goal (standing l1)))
