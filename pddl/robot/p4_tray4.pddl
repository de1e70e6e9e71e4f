; P4 of Karlsson et al. 2012: 4 cans onto a tray that just fits 4 (scenes/p4_tray4.toml).
(define (problem p4_tray4)
  (:domain robot)
  (:objects right - hand
            top - grasp
            tray - region
            can1 can2 can3 can4 - movable)
  (:init (empty right)
         (graspable can1) (clear can1) (graspable can2) (clear can2) (graspable can3) (clear can3) (graspable can4) (clear can4))
  (:goal (and (in can1 tray) (in can2 tray) (in can3 tray) (in can4 tray))))
