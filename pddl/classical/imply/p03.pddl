; An imply in the goal: the vault was visited, so it must be locked.  Optimum 2 (lock-vault, leave).
(define (problem vault-lock)
  (:domain vault)
  (:init (inside) (visited-vault))
  (:goal (and (outside) (imply (visited-vault) (vault-locked)))))
