; Three discs of radius 1 in an 8 x 8 rectangle: plenty of room, so every disc is placed
; by one of its own first samples and no geometric backtracking is needed.
(define (problem roomy-2d-3)
  (:domain trays)
  (:objects d1 d2 d3 - disc t1 - tray)
  (:init (free d1) (free d2) (free d3))
  (:goal (and (in d1 t1) (in d2 t1) (in d3 t1))))
