; A letter and a parcel both ride the bike: both alternatives of the `either` must be grounded.
; Optimum 5 (load-light twice, drive, unload twice).
(define (problem courier-light)
  (:domain typed-courier)
  (:objects market harbour - shop  van1 - truck  bike1 - bike  note1 - letter  pack1 - parcel)
  (:init (road hub market) (road market hub) (road market harbour) (road harbour market)
         (at van1 hub) (at bike1 market) (at note1 market) (at pack1 market))
  (:goal (and (at note1 harbour) (at pack1 harbour))))
