; For tests/test_validate.py with domains/ghtp3/domain.pddl and tests/data/validate-scene.yaml:
; move S from stack-1 (on B) to the empty stack-2; M sits alone on stack-3.
(define (problem validate-move-s)
  (:domain ghtp)
  (:objects
    R - robot
    S B M - obj
    floor-1 floor-2 floor-3 - floor
    stack-1 stack-2 stack-3 h0 h1 h2 initial - position_type)
  (:init
    (on_top stack-1 S) (stacked S B) (stacked B floor-1)
    (on_top stack-2 floor-2) (on_top stack-3 M) (stacked M floor-3)
    (height stack-1 h2) (height stack-2 h0) (height stack-3 h1)
    (minus_height h1 h0) (minus_height h2 h1)
    (bigger_than B S) (bigger_than M S)
    (bigger_than floor-1 S) (bigger_than floor-2 S) (bigger_than floor-3 S))
  (:goal (and (on_top stack-2 S) (height stack-2 h1))))
