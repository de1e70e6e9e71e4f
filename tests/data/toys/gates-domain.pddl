(define (domain gates)
  (:requirements :strips :typing :disjunctive-preconditions)
  (:types gate)
  (:predicates (passed ?g - gate) (can-pass ?g - gate) (is-passed ?g - gate))
  (:modules
    (can-pass ?g - gate conditionchecker gates.can-pass)
    (is-passed ?g - gate effect gates.is-passed))
  (:action pass
    :parameters (?g - gate)
    :precondition (can-pass ?g)
    :effect (and (passed ?g) (is-passed ?g))))
