; Demonstration 1 of Karlsson et al. 2012: two cups on the table in front of the
; robot go into the red region on its left.  Scene: scenes/demo1.toml.
(define (problem demo1)
  (:domain robot)
  (:objects left right - hand
            top - grasp
            red-left green-right grey-front - region
            cup1 cup2 - movable)
  (:init (empty left) (empty right) (graspable cup1) (graspable cup2) (clear cup1) (clear cup2))
  (:goal (and (in cup1 red-left) (in cup2 red-left))))
