(define (problem oneway-abc)
  (:domain oneway)
  (:objects a b c)
  (:init (at a) (fuel) (link a b) (link b c))  ; two moves needed, fuel for one
  (:goal (visited c)))
