; optimal plan length: 10. Reverse the tower a-b-c-d-e (a on top).
(define (problem blocks-5)
  (:domain blocks)
  (:objects a b c d e)
  (:init (handempty) (on a b) (on b c) (on c d) (on d e) (ontable e) (clear a))
  (:goal (and (on e d) (on d c) (on c b) (on b a))))
