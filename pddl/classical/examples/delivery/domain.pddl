; Trucks carry packages along roads between places; written for this project.
(define (domain delivery)
  (:requirements :strips :typing)
  (:types place package truck)
  (:predicates (road ?a ?b - place) (at ?t - truck ?p - place) (in ?k - package ?p - place)
               (loaded ?k - package ?t - truck))
  (:action drive
    :parameters (?t - truck ?from ?to - place)
    :precondition (and (at ?t ?from) (road ?from ?to))
    :effect (and (at ?t ?to) (not (at ?t ?from))))
  (:action load
    :parameters (?k - package ?t - truck ?p - place)
    :precondition (and (at ?t ?p) (in ?k ?p))
    :effect (and (loaded ?k ?t) (not (in ?k ?p))))
  (:action unload
    :parameters (?k - package ?t - truck ?p - place)
    :precondition (and (at ?t ?p) (loaded ?k ?t))
    :effect (and (in ?k ?p) (not (loaded ?k ?t)))))
