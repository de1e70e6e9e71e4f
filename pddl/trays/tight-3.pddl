; Three discs in a 1-D tray of length 8.75: small d1 (radius 1), big d2 (radius 2), small d3
; (radius 1) -- 8 of the 8.75 units are taken.  The first sample of d1 is the middle of the
; tray, which leaves no room for d2 on either side.  Solvable only with geometric backtracking.
(define (problem tight-3)
  (:domain trays)
  (:objects d1 d2 d3 - disc t1 - tray)
  (:init (free d1) (free d2) (free d3))
  (:goal (and (in d1 t1) (in d2 t1) (in d3 t1))))
