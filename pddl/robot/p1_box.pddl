; P1 of Karlsson et al. 2012: a large box stands in the middle of the table
; (scenes/p1_box.toml).  Cup1 stands on the right, in green, out of the left arm's
; reach; red is out of the right arm's reach.  Nothing here forbids carrying the cup
; straight across: those placements fail geometrically, and the plan found puts the
; cup on the box top, moves the right hand away and lets the left hand take it.
(define (problem p1_box)
  (:domain robot)
  (:objects left right - hand
            top - grasp
            red-left green-right box-top - region
            cup1 - movable)
  (:init (empty left) (empty right) (graspable cup1) (clear cup1) (in cup1 green-right))
  (:goal (in cup1 red-left)))
