; A disjunctive goal: reach c, or stand in b with a ticket.
; Optimum 2 (buy-ticket, pass); reaching c would take 3.
(define (problem checkpoints-either-goal)
  (:domain checkpoints)
  (:objects a b c - zone)
  (:init (at a) (link a b) (link b a) (link b c) (link c b) (office a))
  (:goal (or (at c) (and (at b) (has-ticket)))))
