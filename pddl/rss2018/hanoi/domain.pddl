;; The Towers of Hanoi of the RA-L 2018 TAMP benchmarks (problem 1): the benchmark's own
;; domain (formalisation by Hector Geffner), its move action unchanged, plus a geometric
;; precondition and effect decided by the attachment package "robot": some arm can pick
;; the disc and put it on ?to's support point (attachments/robot/support_moves.py).
;; Which disc starts on what, and what is clear, is observed in the scene ("observer"):
;; a problem file that disagrees with its scene is warned about and the scene is followed.
;; Solve with the benchmark's problem files and XML scenes:
;;   tamp solve pddl/rss2018/hanoi/domain.pddl .../problem1/hanoi_pb_3.pddl \
;;        --scene .../problem1/hanoi_xml/hanoi3.xml
(define (domain hanoi)
  (:requirements :strips)
  (:predicates (clear ?x) (on ?x ?y) (smaller ?x ?y)
               ; external predicates, decided by the attachments:
               (can-move-disc ?disc ?to) (is-moved ?disc ?to))
  (:modules
    (on ?x ?y observer robot.rests-on)
    (clear ?x observer robot.free-on-top)
    (can-move-disc ?disc ?to conditionchecker robot.can-move-disc)
    (is-moved ?disc ?to effect robot.is-moved))

  (:action move
    :parameters (?disc ?from ?to)
    :precondition (and (smaller ?to ?disc) (on ?disc ?from)
                       (clear ?disc) (clear ?to)
                       (can-move-disc ?disc ?to))
    :effect  (and (clear ?from) (on ?disc ?to) (not (on ?disc ?from))
                  (not (clear ?to))
                  (is-moved ?disc ?to)))
)
