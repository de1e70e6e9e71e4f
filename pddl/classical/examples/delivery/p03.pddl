; optimal plan length: 16. Two trucks, a depot in the middle of a star of four places, four packages.
(define (problem delivery-4)
  (:domain delivery)
  (:objects depot p1 p2 p3 p4 - place k1 k2 k3 k4 - package t1 t2 - truck)
  (:init (road depot p1) (road p1 depot) (road depot p2) (road p2 depot)
         (road depot p3) (road p3 depot) (road depot p4) (road p4 depot)
         (at t1 depot) (at t2 p3) (in k1 p1) (in k2 p2) (in k3 p3) (in k4 p4))
  (:goal (and (in k1 p2) (in k2 p3) (in k3 p4) (in k4 p1))))
