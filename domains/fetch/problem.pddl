; fetch: a mobile robot F brings D1 and D2 from the far sites to the handover site; the arm P puts
; them away on the shelf behind a low wall (domains/relay/domain.pddl). The scene decides who reaches what.
(define (problem fetch)
  (:domain relay)
  (:objects
    P F - robot
    D1 D2 - obj
    far-1 far-2 handover shelf-1 shelf-2 initial - position_type)
  (:init
    (rests D1 far-1) (rests D2 far-2)
    (free handover) (free shelf-1) (free shelf-2))
  (:goal (and (rests D1 shelf-1) (rests D2 shelf-2))))
