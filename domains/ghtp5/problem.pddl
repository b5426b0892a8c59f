; GHTP-5: five disks from stack-1 to stack-3, one fork-lift (domains/ghtp3/domain.pddl). Robot and
; disk positions, composed robots and basic facts come from the scene file (domains/ghtp5/scene.yaml
; on the open floor, domains/ghtp5-obstacle/scene.yaml with the instance-(3) walls).
(define (problem ghtp5)
  (:domain ghtp)
  (:objects
    R - robot
    S M L X B - obj
    floor-1 floor-2 floor-3 - floor
    stack-1 stack-2 stack-3 h0 h1 h2 h3 h4 h5 initial - position_type)
  (:init
    (on_top stack-1 S) (stacked S M) (stacked M L) (stacked L X) (stacked X B) (stacked B floor-1)
    (on_top stack-2 floor-2) (on_top stack-3 floor-3)
    (height stack-1 h5) (height stack-2 h0) (height stack-3 h0)
    (minus_height h1 h0) (minus_height h2 h1) (minus_height h3 h2) (minus_height h4 h3) (minus_height h5 h4)
    (bigger_than M S) (bigger_than L S) (bigger_than L M) (bigger_than X S) (bigger_than X M) (bigger_than X L) (bigger_than B S) (bigger_than B M) (bigger_than B L) (bigger_than B X)
    (bigger_than floor-1 S) (bigger_than floor-1 M) (bigger_than floor-1 L) (bigger_than floor-1 X) (bigger_than floor-1 B)
    (bigger_than floor-2 S) (bigger_than floor-2 M) (bigger_than floor-2 L) (bigger_than floor-2 X) (bigger_than floor-2 B)
    (bigger_than floor-3 S) (bigger_than floor-3 M) (bigger_than floor-3 L) (bigger_than floor-3 X) (bigger_than floor-3 B))
  (:goal (and (on_top stack-3 S) (height stack-3 h5))))
