; optimal plan length: 17. 6 balls from room a to room b.
(define (problem gripper-6)
  (:domain gripper)
  (:objects rooma roomb left right ball1 ball2 ball3 ball4 ball5 ball6)
  (:init (room rooma) (room roomb) (gripper left) (gripper right) (free left) (free right) (at-robby rooma) (ball ball1) (at ball1 rooma) (ball ball2) (at ball2 rooma) (ball ball3) (at ball3 rooma) (ball ball4) (at ball4 rooma) (ball ball5) (at ball5 rooma) (ball ball6) (at ball6 rooma))
  (:goal (and (at ball1 roomb) (at ball2 roomb) (at ball3 roomb) (at ball4 roomb) (at ball5 roomb) (at ball6 roomb))))
