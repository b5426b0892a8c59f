; arm-hanoi: three disks from stack-1 to stack-3, one arm (R). The arm and disk positions, the
; composed robots and all basic facts come from the scene file (scene.yaml).
(define (problem ghtp3)
  (:domain ghtp)
  (:objects
    R - robot
    S M B - obj
    floor-1 floor-2 floor-3 - floor
    stack-1 stack-2 stack-3 h0 h1 h2 h3 initial - position_type)
  (:init
    (on_top stack-1 S) (stacked S M) (stacked M B) (stacked B floor-1)
    (on_top stack-2 floor-2) (on_top stack-3 floor-3)
    (height stack-1 h3) (height stack-2 h0) (height stack-3 h0)
    (minus_height h1 h0) (minus_height h2 h1) (minus_height h3 h2)
    (bigger_than M S) (bigger_than B S) (bigger_than B M)
    (bigger_than floor-1 S) (bigger_than floor-1 M) (bigger_than floor-1 B)
    (bigger_than floor-2 S) (bigger_than floor-2 M) (bigger_than floor-2 B)
    (bigger_than floor-3 S) (bigger_than floor-3 M) (bigger_than floor-3 B))
  (:goal (and (on_top stack-3 S) (height stack-3 h3))))
