; P2 of Karlsson et al. 2012: 2 cans onto a tray that just fits 2 (scenes/p2_tray2.toml).
(define (problem p2_tray2)
  (:domain robot)
  (:objects right - hand
            top - grasp
            tray - region
            can1 can2 - movable)
  (:init (empty right)
         (graspable can1) (clear can1) (graspable can2) (clear can2))
  (:goal (and (in can1 tray) (in can2 tray))))
