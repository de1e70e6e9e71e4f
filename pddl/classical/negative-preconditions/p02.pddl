; A negative goal: the light of the hall must be off.  Optimum 2 (switch-off, walk); 1 if it were ignored.
(define (problem gallery-lights)
  (:domain gallery)
  (:objects hall east - room)
  (:init (at hall) (door hall east) (door east hall) (lit hall))
  (:goal (and (at east) (not (lit hall)))))
