; Everyone to r3.  Optimum 3 (evacuate r1 r2, walk r1 r2, evacuate r2 r3).
(define (problem broadcast-evacuate)
  (:domain broadcast)
  (:objects ann bob cid - person  r1 r2 r3 - room)
  (:init (at r1) (door r1 r2) (door r2 r3) (in ann r1) (in bob r1) (in cid r2))
  (:goal (and (in ann r3) (in bob r3) (in cid r3))))
