; Not even relaxed-reachable: no corridor leads to the key.
(define (problem one-way-blocked)
  (:domain one-way)
  (:objects c1 c2 c3 - cell)
  (:init (at c1) (corridor c1 c2) (corridor c2 c1) (key-at c3))
  (:goal (has-key)))
