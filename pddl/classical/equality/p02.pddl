; Bob may sign the book only once he holds it.  Optimum 2 (give, sign); 1 if `=` were ignored.
(define (problem lending-sign)
  (:domain lending)
  (:objects alice bob - agent  book - item)
  (:init (has alice book))
  (:goal (signed book bob)))
