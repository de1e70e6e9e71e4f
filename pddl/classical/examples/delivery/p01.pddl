; optimal plan length: 9. One truck on a line of three places, two packages to swap ends.
(define (problem delivery-2)
  (:domain delivery)
  (:objects west middle east - place k1 k2 - package t1 - truck)
  (:init (road west middle) (road middle west) (road middle east) (road east middle)
         (at t1 middle) (in k1 west) (in k2 east))
  (:goal (and (in k1 east) (in k2 west))))
