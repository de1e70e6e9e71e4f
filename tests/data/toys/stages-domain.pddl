(define (domain stages)
  (:requirements :strips :typing)
  (:types lamp)
  (:predicates (boxed ?l - lamp) (standing ?l - lamp) (first ?l - lamp) (after ?l ?m - lamp)
               (can-stand ?l - lamp) (stands ?l - lamp))
  (:modules
    (can-stand ?l - lamp conditionchecker stages.can-stand)
    (stands ?l - lamp effect stages.stands))
  (:action put-first
    :parameters (?l - lamp)
    :precondition (and (boxed ?l) (first ?l) (can-stand ?l))
    :effect (and (not (boxed ?l)) (standing ?l) (stands ?l)))
  (:action put-after
    :parameters (?l ?m - lamp)
    :precondition (and (boxed ?l) (after ?l ?m) (standing ?m) (can-stand ?l))
    :effect (and (not (boxed ?l)) (standing ?l) (stands ?l))))
