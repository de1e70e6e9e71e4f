; A round trip on asymmetric roads.  Optimum 4: s-x-y-s (2+1+1) visits all three and ends at s;
; going back x-s directly costs 5, and honking at s first only adds cost.
(define (problem roads-tour)
  (:domain roads)
  (:objects s x y - place)
  (:init (= (total-cost) 0) (at s)
         (road s x) (= (road-length s x) 2)
         (road x s) (= (road-length x s) 5)
         (road x y) (= (road-length x y) 1)
         (road y s) (= (road-length y s) 1)
         (road s y) (= (road-length s y) 7))
  (:goal (and (visited s) (visited x) (visited y) (at s)))
  (:metric minimize (total-cost)))
