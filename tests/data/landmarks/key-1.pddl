(define (problem key-1) (:domain key)
  (:init (at-a) (key-at-b))
  (:goal (at-c)))
