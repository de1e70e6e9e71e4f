; Four discs of radius 1 in a 5.75 x 5 rectangle, a tray that just takes them in a 2 x 2
; block (4 x 4).  The first Halton sample puts d1 near the middle; the others then do not
; all fit.  Solvable only with geometric backtracking.
(define (problem tight-2d-4)
  (:domain trays)
  (:objects d1 d2 d3 d4 - disc t1 - tray)
  (:init (free d1) (free d2) (free d3) (free d4))
  (:goal (and (in d1 t1) (in d2 t1) (in d3 t1) (in d4 t1))))
