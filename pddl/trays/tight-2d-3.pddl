; Three discs of radius 1 in a 5.5 x 5 rectangle.  The first Halton sample puts d1 near the
; middle, (2.75, 2.0); the other two then do not fit.  Solvable only with geometric
; backtracking.
(define (problem tight-2d-3)
  (:domain trays)
  (:objects d1 d2 d3 - disc t1 - tray)
  (:init (free d1) (free d2) (free d3))
  (:goal (and (in d1 t1) (in d2 t1) (in d3 t1))))
