; A universal goal: every machine serviced.  Optimum 3 (switch-off pump1, service twice).
(define (problem shutdown-service)
  (:domain shutdown)
  (:objects pump1 - pump  press1 - press)
  (:init (running pump1) (stopped press1))
  (:goal (forall (?m - machine) (serviced ?m))))
