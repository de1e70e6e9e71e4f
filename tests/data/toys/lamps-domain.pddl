(define (domain lamps)
  (:requirements :strips :typing)
  (:types lamp)
  (:predicates (boxed ?l - lamp) (standing ?l - lamp)
               (can-put ?l - lamp) (is-put ?l - lamp) (lit ?l - lamp))
  (:modules
    (can-put ?l - lamp conditionchecker lamps.can-put)
    (is-put ?l - lamp effect lamps.is-put)
    (lit ?l - lamp conditionchecker lamps.lit))
  (:action put
    :parameters (?l - lamp)
    :precondition (and (boxed ?l) (can-put ?l))
    :effect (and (not (boxed ?l)) (standing ?l) (is-put ?l))))
