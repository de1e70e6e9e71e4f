; optimal plan length: 6. A tower c-a (c on top) and b, d on the table; build a-b-c-d.
(define (problem blocks-4)
  (:domain blocks)
  (:objects a b c d)
  (:init (handempty) (on c a) (ontable a) (ontable b) (ontable d) (clear c) (clear b) (clear d))
  (:goal (and (on a b) (on b c) (on c d))))
