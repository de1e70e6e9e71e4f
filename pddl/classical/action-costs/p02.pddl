; Four train legs would cost 12: flying (10) is cheapest here.
(define (problem travel-fly)
  (:domain travel)
  (:objects a b c d e - city)
  (:init (= (total-cost) 0) (at a) (airport a) (airport e)
         (rail a b) (rail b c) (rail c d) (rail d e))
  (:goal (at e))
  (:metric minimize (total-cost)))
