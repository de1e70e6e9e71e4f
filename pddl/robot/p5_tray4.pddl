; P5 of Karlsson et al. 2012: 2 cans onto a tray for 4 (scenes/p5_tray4.toml).
(define (problem p5_tray4)
  (:domain robot)
  (:objects right - hand
            top - grasp
            tray - region
            can1 can2 - movable)
  (:init (empty right)
         (graspable can1) (clear can1) (graspable can2) (clear can2))
  (:goal (and (in can1 tray) (in can2 tray))))
