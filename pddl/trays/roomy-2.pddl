; Two discs of radius 1 in a 1-D tray of length 9, room for four: d1 goes to the middle
; (4.5) and d2 finds a place beside it without touching d1 again.  No geometric
; backtracking is needed (the seed paper's P5: 2 cans on a tray for 4).
(define (problem roomy-2)
  (:domain trays)
  (:objects d1 d2 - disc t1 - tray)
  (:init (free d1) (free d2))
  (:goal (and (in d1 t1) (in d2 t1))))
