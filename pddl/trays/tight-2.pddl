; Two discs of radius 1 in a tray of length 4.5: the first sample puts disc 1 in the middle,
; which leaves no room for disc 2.  Solvable only with geometric backtracking.
(define (problem tight-2)
  (:domain trays)
  (:objects d1 d2 - disc t1 - tray)
  (:init (free d1) (free d2))
  (:goal (and (in d1 t1) (in d2 t1))))
