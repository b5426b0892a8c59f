; arm-relay: D1 and D2 from the south sites to the north ones (domains/relay/domain.pddl). The
; scene decides which arm reaches what; the problem names no arm's side.
(define (problem arm-relay)
  (:domain relay)
  (:objects
    A B - robot
    D1 D2 - obj
    stack-s1 stack-s2 counter stack-n1 stack-n2 initial - position_type)
  (:init
    (rests D1 stack-s1) (rests D2 stack-s2)
    (free counter) (free stack-n1) (free stack-n2))
  (:goal (and (rests D1 stack-n1) (rests D2 stack-n2))))
