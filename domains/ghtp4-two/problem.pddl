; GHTP-4 with two fork-lifts: four disks from stack-1 to stack-3 (domains/ghtp3/domain.pddl), R
; and R2 both able to take every disk. Robot and disk positions, the composed robots and the
; basic facts come from the scene file (scene.yaml).
(define (problem ghtp4-two)
  (:domain ghtp)
  (:objects
    R R2 - robot
    S M L B - obj
    floor-1 floor-2 floor-3 - floor
    stack-1 stack-2 stack-3 h0 h1 h2 h3 h4 initial - position_type)
  (:init
    (on_top stack-1 S) (stacked S M) (stacked M L) (stacked L B) (stacked B floor-1)
    (on_top stack-2 floor-2) (on_top stack-3 floor-3)
    (height stack-1 h4) (height stack-2 h0) (height stack-3 h0)
    (minus_height h1 h0) (minus_height h2 h1) (minus_height h3 h2) (minus_height h4 h3)
    (bigger_than M S) (bigger_than L S) (bigger_than B S) (bigger_than L M) (bigger_than B M) (bigger_than B L)
    (bigger_than floor-1 S) (bigger_than floor-1 M) (bigger_than floor-1 L) (bigger_than floor-1 B)
    (bigger_than floor-2 S) (bigger_than floor-2 M) (bigger_than floor-2 L) (bigger_than floor-2 B)
    (bigger_than floor-3 S) (bigger_than floor-3 M) (bigger_than floor-3 L) (bigger_than floor-3 B))
  (:goal (and (on_top stack-3 S) (height stack-3 h4))))
