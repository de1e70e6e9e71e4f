(define (domain ranked-bad)
  (:requirements :strips :typing)
  (:types lamp)
  (:predicates (boxed ?l - lamp) (standing ?l - lamp)
               (can-put ?l - lamp) (is-put ?l - lamp) (lit ?l - lamp))
  (:modules
    (can-put ?l - lamp conditionchecker ranked.can-put-badly)
    (is-put ?l - lamp effect ranked.is-put)
    (lit ?l - lamp conditionchecker ranked.can-put))
  (:action put
    :parameters (?l - lamp)
    :precondition (and (boxed ?l) (can-put ?l))
    :effect (and (not (boxed ?l)) (standing ?l) (is-put ?l))))
