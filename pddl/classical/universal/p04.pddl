; A universal goal over a type without objects holds at once: optimum 0 (the empty plan).
(define (problem shutdown-no-pumps)
  (:domain shutdown)
  (:objects press1 - press)
  (:init (running press1))
  (:goal (forall (?m - pump) (serviced ?m))))
