; Two discs of radius 1 in a 1-D tray of length 5.5, picked and placed one at a time:
; (pick d1) (place d1 t1) (pick d2) (place d2 t1).  The middle, d1's first sample, leaves
; no room for d2; backtracking moves d1 and replays (pick d2) before placing d2 again.
(define (problem hand-tight-2)
  (:domain trays-hand)
  (:objects d1 d2 - disc t1 - tray)
  (:init (free d1) (free d2) (hand-empty))
  (:goal (and (in d1 t1) (in d2 t1))))
