; The problem every bad domain here is paired with (their errors come before any geometry).
(define (problem bad)
  (:domain trays)
  (:objects d1 d2 - disc t1 - tray)
  (:init (free d1) (free d2))
  (:goal (and (in d1 t1) (in d2 t1))))
