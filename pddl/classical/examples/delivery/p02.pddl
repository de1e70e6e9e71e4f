; optimal plan length: 11. Two trucks on a ring of four places, three packages.
(define (problem delivery-3)
  (:domain delivery)
  (:objects n e s w - place k1 k2 k3 - package t1 t2 - truck)
  (:init (road n e) (road e n) (road e s) (road s e) (road s w) (road w s) (road w n) (road n w)
         (at t1 n) (at t2 s) (in k1 n) (in k2 e) (in k3 w))
  (:goal (and (in k1 s) (in k2 w) (in k3 e))))
