; optimal plan length: 5. 2 balls from room a to room b.
(define (problem gripper-2)
  (:domain gripper)
  (:objects rooma roomb left right ball1 ball2)
  (:init (room rooma) (room roomb) (gripper left) (gripper right) (free left) (free right) (at-robby rooma) (ball ball1) (at ball1 rooma) (ball ball2) (at ball2 rooma))
  (:goal (and (at ball1 roomb) (at ball2 roomb))))
