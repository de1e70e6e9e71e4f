; A hand-checked landmark example (tests/test_landmarks.py): fetch the key in room b,
; unlock the door to room c, go through.
(define (domain key)
  (:requirements :strips)
  (:predicates (at-a) (at-b) (at-c) (key-at-b) (have-key) (open))
  (:action go-ab :precondition (at-a) :effect (and (at-b) (not (at-a))))
  (:action go-ba :precondition (at-b) :effect (and (at-a) (not (at-b))))
  (:action take-key :precondition (and (at-b) (key-at-b)) :effect (and (have-key) (not (key-at-b))))
  (:action unlock :precondition (and (at-b) (have-key)) :effect (open))
  (:action go-bc :precondition (and (at-b) (open)) :effect (and (at-c) (not (at-b)))))
