; Relay: D1 and D2 from the west stacks to the east stacks (domains/relay/domain.pddl). The scene
; decides who can reach what; the problem names no robot's side. Robot and object positions, the
; composed robots and the basic facts come from the scene file (scene.yaml).
(define (problem relay)
  (:domain relay)
  (:objects
    R1 R2 - robot
    D1 D2 - obj
    stack-w1 stack-w2 counter stack-e1 stack-e2 initial - position_type)
  (:init
    (rests D1 stack-w1) (rests D2 stack-w2)
    (free counter) (free stack-e1) (free stack-e2))
  (:goal (and (rests D1 stack-e1) (rests D2 stack-e2))))
