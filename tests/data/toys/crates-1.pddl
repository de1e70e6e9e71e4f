; c1 goes to the goal spot; c2 stands where the goal wants it, but (with the option
; guards=...) in the way; c3-c5 are free to move and wanted nowhere.
(define (problem crates-1) (:domain crates)
  (:objects c1 c2 c3 c4 c5 - crate back front goal s3 s4 s5 spare - spot)
  (:init (hand-empty) (at c1 back) (at c2 front) (at c3 s3) (at c4 s4) (at c5 s5))
  (:goal (and (at c1 goal) (at c2 front))))
