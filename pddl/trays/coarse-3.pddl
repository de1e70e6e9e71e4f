; Three discs in a 1-D tray of length 9, meant for a coarse resolution: run it with
; --resolution can-place=4.  d1 is big (radius 2.5), d2 and d3 are small (radius 0.5).
; With 4 samples per place action, d1's first sample (the middle, 4.5) leaves a single
; sample for d2 and none for d3; geometric backtracking must move d1 twice (to 3.5, then
; 5.5) before all three fit.  tests/test_backtracking.py derives the whole trace by hand.
(define (problem coarse-3)
  (:domain trays)
  (:objects d1 d2 d3 - disc t1 - tray)
  (:init (free d1) (free d2) (free d3))
  (:goal (and (in d1 t1) (in d2 t1) (in d3 t1))))
