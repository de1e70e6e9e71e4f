; The file believes box1 is on shelf1; the package sees it on shelf2.
(define (problem misplaced)
  (:domain shelves)
  (:objects box1 box2 - box shelf1 shelf2 shelf3 - shelf)
  (:init (on-shelf box1 shelf1))
  (:goal (on-shelf box1 shelf3)))
