;; Blocksworld under a ceiling, of the RA-L 2018 TAMP benchmarks (problem 2): the
;; benchmark's own four actions, unchanged, plus geometric preconditions and effects decided
;; by the attachment package "robot" (attachments/robot/support_moves.py):
;;   can-pick-up ?ob       some empty arm can grasp ?ob where it rests, nothing resting on it;
;;   can-put-on ?ob ?s     the arm holding ?ob can set it on ?s's support region (a surface
;;                         of the table or a tray, or the top of a block), under the ceiling,
;;                         and go back home.
;; Where the blocks start is observed in the scene ("observer" below): the benchmark's
;; problem files disagree with their XML scenes (C: a on the blue tray in the PDDL, on the
;; table in the XML; (clear b) missing), and the planner reports each atom it takes from
;; the scene instead of the file.
;; Solve with the benchmark's problem files and XML scenes:
;;   tamp solve pddl/rss2018/blocksworld/domain.pddl .../problem2/blocksworld_pb_C.pddl \
;;        --scene .../problem2/blocksworld_xml/blocksworldC.xml
(define (domain blocksworld)
  (:requirements :strips :typing :equality)
  (:types objs surface)
  (:predicates (clear ?x - objs)
               (on-surface ?x - objs ?surf - surface)
               (arm-empty)
               (holding ?x - objs)
               (on ?x - objs ?y - objs)
               ; external predicates, decided by the attachments:
               (can-pick-up ?ob) (is-picked-up ?ob)
               (can-put-on ?ob ?support) (is-put-on ?ob ?support))
  (:modules
    (on-surface ?x - objs ?surf - surface observer robot.rests-on)
    (on ?x - objs ?y - objs observer robot.rests-on)
    (clear ?x - objs observer robot.free-on-top)
    (can-pick-up ?ob conditionchecker robot.can-pick-up)
    (is-picked-up ?ob effect robot.is-picked-up)
    (can-put-on ?ob ?support conditionchecker robot.can-put-on)
    (is-put-on ?ob ?support effect robot.is-put-on))

  (:action pickup
    :parameters (?ob - objs ?surf - surface)
    :precondition (and (clear ?ob) (on-surface ?ob ?surf) (arm-empty) (can-pick-up ?ob))
    :effect (and (holding ?ob) (not (clear ?ob)) (not (on-surface ?ob ?surf))
                 (not (arm-empty)) (is-picked-up ?ob)))

  (:action putdown
    :parameters (?ob - objs ?surf - surface)
    :precondition (and (holding ?ob) (can-put-on ?ob ?surf))
    :effect (and (clear ?ob) (arm-empty) (on-surface ?ob ?surf)
                 (not (holding ?ob)) (is-put-on ?ob ?surf)))

  (:action stack
    :parameters (?ob - objs ?underob - objs)
    :precondition (and (clear ?underob) (holding ?ob) (can-put-on ?ob ?underob))
    :effect (and (arm-empty) (clear ?ob) (on ?ob ?underob)
                 (not (clear ?underob)) (not (holding ?ob)) (is-put-on ?ob ?underob)))

  (:action unstack
    :parameters (?ob - objs ?underob - objs)
    :precondition (and (on ?ob ?underob) (clear ?ob) (arm-empty) (can-pick-up ?ob))
    :effect (and (holding ?ob) (clear ?underob)
                 (not (on ?ob ?underob)) (not (clear ?ob)) (not (arm-empty)) (is-picked-up ?ob)))
)
