;; Clutter, of the RA-L 2018 TAMP benchmarks (problem 3; problem 4, "non-monotonic", declares
;; this domain too): the benchmark's own four actions, unchanged, plus the geometric
;; preconditions and effects of the attachment package "robot" (as for blocksworld,
;; attachments/robot/support_moves.py):
;;   can-pick-up ?ob       some empty arm can grasp ?ob where it rests, nothing resting on it
;;                         (an object in the way of every grasp makes it fail, naming it);
;;   can-put-on ?ob ?s     the arm holding ?ob can set it on ?s's support region, then go home.
;; Where the objects start is observed in the scene (on-surface, on).
;; Problem 3's four tables stand 4.4 m apart, beyond two arms on a fixed base: the robot
;; then drives between one station per table (attachments/robot/README.md, rule 9), inside
;; the pick or put that needs it, so the actions stay the benchmark's own.
;;   tamp solve pddl/rss2018/clutter/domain.pddl <problem.pddl> --scene <scene.xml>
(define (domain clutter)
  (:requirements :strips :typing :equality)
  (:types objs surface)
  (:predicates (on-surface ?x - objs ?surf - surface)
               (arm-empty)
               (holding ?x - objs)
               (on ?x - objs ?y - objs)
               ; external predicates, decided by the attachments:
               (can-pick-up ?ob) (is-picked-up ?ob)
               (can-put-on ?ob ?support) (is-put-on ?ob ?support))
  (:modules
    (on-surface ?x - objs ?surf - surface observer robot.rests-on)
    (on ?x - objs ?y - objs observer robot.rests-on)
    (can-pick-up ?ob conditionchecker robot.can-pick-up)
    (is-picked-up ?ob effect robot.is-picked-up)
    (can-put-on ?ob ?support conditionchecker robot.can-put-on)
    (is-put-on ?ob ?support effect robot.is-put-on))

  (:action pickup
    :parameters (?ob - objs ?surf - surface)
    :precondition (and (on-surface ?ob ?surf) (arm-empty) (can-pick-up ?ob))
    :effect (and (holding ?ob) (not (on-surface ?ob ?surf)) (not (arm-empty)) (is-picked-up ?ob)))

  (:action putdown
    :parameters (?ob - objs ?surf - surface)
    :precondition (and (holding ?ob) (can-put-on ?ob ?surf))
    :effect (and (arm-empty) (on-surface ?ob ?surf) (not (holding ?ob)) (is-put-on ?ob ?surf)))

  (:action stack
    :parameters (?ob - objs ?underob - objs)
    :precondition (and (holding ?ob) (can-put-on ?ob ?underob))
    :effect (and (arm-empty) (on ?ob ?underob) (not (holding ?ob)) (is-put-on ?ob ?underob)))

  (:action unstack
    :parameters (?ob - objs ?underob - objs)
    :precondition (and (on ?ob ?underob) (arm-empty) (can-pick-up ?ob))
    :effect (and (holding ?ob) (not (on ?ob ?underob)) (not (arm-empty)) (is-picked-up ?ob)))
)
