; Bring the cat to the study and switch its lamp on.  Optimum 3 (grab, walk, toggle);
; 2 if the cat moved without being held.
(define (problem lamps-cat)
  (:domain lamps)
  (:objects den study - room  l3 - lamp)
  (:init (at den) (door den study) (door study den) (cat-at den) (in l3 study))
  (:goal (and (cat-at study) (on l3))))
