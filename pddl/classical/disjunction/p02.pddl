; Passage is free on both links (the third disjunct).  Optimum 2 (pass, pass).
(define (problem checkpoints-free)
  (:domain checkpoints)
  (:objects a b c - zone)
  (:init (at a) (link a b) (link b a) (link b c) (link c b)
         (free-passage a b) (free-passage b c) (badge-at c) (office a))
  (:goal (at c)))
