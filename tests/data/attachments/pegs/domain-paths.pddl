; The same domain naming the outside package by Python paths (module:callable): it needs
; outside_pkg importable (PYTHONPATH=tests/data/attachments), and no --attachments.
(define (domain pegs)
  (:requirements :strips :typing)
  (:types ring rail)
  (:predicates
    (loose ?g - ring)
    (hung ?g - ring ?r - rail)
    (can-hang ?g - ring ?r - rail)
    (is-hung ?g - ring ?r - rail))
  (:modules
    (can-hang ?g - ring ?r - rail conditionchecker outside_pkg:can_hang)
    (is-hung ?g - ring ?r - rail effect outside_pkg:is_hung))
  (:action hang
    :parameters (?g - ring ?r - rail)
    :precondition (and (loose ?g) (can-hang ?g ?r))
    :effect (and (not (loose ?g)) (hung ?g ?r) (is-hung ?g ?r))))
