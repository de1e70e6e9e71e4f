; A universal goal over an `either` type: every parcel and letter at the harbour, the crate
; may stay.  Optimum 5 (the bike carries both); more if the crate had to come too.
(define (problem courier-all-light)
  (:domain typed-courier)
  (:requirements :universal-preconditions)
  (:objects market harbour - shop  van1 - truck  bike1 - bike
            note1 - letter  pack1 - parcel  box1 - crate)
  (:init (road hub market) (road market hub) (road market harbour) (road harbour market)
         (at van1 hub) (at bike1 market) (at note1 market) (at pack1 market) (at box1 market))
  (:goal (forall (?c - (either parcel letter)) (at ?c harbour))))
