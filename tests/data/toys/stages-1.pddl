(define (problem stages-1) (:domain stages)
  (:objects a b - lamp)
  (:init (boxed a) (boxed b) (first a) (after b a))
  (:goal (and (standing a) (standing b))))
