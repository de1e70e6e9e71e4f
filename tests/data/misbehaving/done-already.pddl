; The goal holds at the start: the plan is empty.
(define (problem done-already)
  (:domain misbehaving)
  (:objects a - thing)
  (:init (gone a))
  (:goal (gone a)))
