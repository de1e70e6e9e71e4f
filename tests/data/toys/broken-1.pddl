(define (problem broken-1) (:domain broken)
  (:objects t - thing)
  (:init (new t))
  (:goal (old t)))
