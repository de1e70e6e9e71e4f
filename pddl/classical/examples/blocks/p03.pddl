; optimal plan length: 12. Two towers of three become two other towers of three.
(define (problem blocks-6)
  (:domain blocks)
  (:objects a b c d e f)
  (:init (handempty) (on a b) (on b c) (ontable c) (on d e) (on e f) (ontable f) (clear a) (clear d))
  (:goal (and (on c e) (on e a) (on f b) (on b d))))
