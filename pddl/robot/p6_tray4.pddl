; P6 of Karlsson et al. 2012: 3 cans onto a tray for 4 (scenes/p6_tray4.toml).
(define (problem p6_tray4)
  (:domain robot)
  (:objects right - hand
            top - grasp
            tray - region
            can1 can2 can3 - movable)
  (:init (empty right)
         (graspable can1) (clear can1) (graspable can2) (clear can2) (graspable can3) (clear can3))
  (:goal (and (in can1 tray) (in can2 tray) (in can3 tray))))
