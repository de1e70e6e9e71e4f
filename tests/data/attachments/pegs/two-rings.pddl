; A rail of 5 pegs, rings a (2 pegs wide) and b (3 wide): they fit only as b on 0-2 and a on
; 3-4 (or the mirror image).  a's first sample covers pegs 2-3, which leaves b no room, so the
; plan needs geometric backtracking.
(define (problem two-rings)
  (:domain pegs)
  (:objects a b - ring r1 - rail)
  (:init (loose a) (loose b))
  (:goal (and (hung a r1) (hung b r1))))
