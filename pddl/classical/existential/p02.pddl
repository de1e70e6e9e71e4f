; An existential goal: some coastal tower lit.  Optimum 2; lighting every coastal tower would take 4.
(define (problem beacons-any-coast)
  (:domain beacons)
  (:objects ann bob - keeper  north south east - tower)
  (:init (at ann north) (asleep ann) (at bob south) (awake bob)
         (path north south) (path south north) (path south east) (path east south)
         (coastal north) (coastal east))
  (:goal (exists (?t - tower) (and (lit ?t) (coastal ?t)))))
