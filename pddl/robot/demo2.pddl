; Demonstration 2 of Karlsson et al. 2012: cup2 goes to the green region on the right;
; cup1 goes first to the grey region in front and then to the red region on the left.
; "First grey, then red" is the goal (was-in cup1 grey-front) with (in cup1 red-left):
; the last place of cup1 is into red, so its visit to grey came before.  Only the right
; arm reaches the cups and only the left arm reaches red (scenes/demo2.toml), so cup1
; is handed over in grey, after the right hand has moved away from it.
(define (problem demo2)
  (:domain robot)
  (:objects left right - hand
            top - grasp
            red-left green-right grey-front - region
            cup1 cup2 - movable)
  (:init (empty left) (empty right) (graspable cup1) (graspable cup2) (clear cup1) (clear cup2))
  (:goal (and (in cup2 green-right) (was-in cup1 grey-front) (in cup1 red-left))))
