; One gate, or three: the heuristic prefers the one gate.
(define (problem gates-1) (:domain gates)
  (:objects g1 g2 g3 g4 - gate)
  (:init)
  (:goal (or (passed g1) (and (passed g2) (passed g3) (passed g4)))))
