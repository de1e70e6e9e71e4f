; A problem that states an external atom in :init (use it with pddl/trays/domain.pddl).
(define (problem in-init)
  (:domain trays)
  (:objects d1 d2 - disc t1 - tray)
  (:init (free d1) (free d2)
         (can-place d1 t1))
  (:goal (and (in d1 t1) (in d2 t1))))
