; Universal conditions inside conjunctions, in a precondition and in the goal.
; Optimum 5 (switch-off pump1, close-hall, service both, lock-hall).
(define (problem shutdown-lock)
  (:domain shutdown)
  (:objects pump1 - pump  press1 - press)
  (:init (running pump1) (stopped press1))
  (:goal (and (hall-locked) (forall (?m - pump) (serviced ?m)))))
