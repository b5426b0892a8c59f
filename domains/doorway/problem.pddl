; Doorway: put the disk D in the doorway (stack-b), then park the robot at the dock beyond it.
; The robot, the disk and the doorway's positions come from the scene file (scene.yaml).
(define (problem doorway)
  (:domain ghtp-park)
  (:objects
    R - robot
    D - obj
    floor-a floor-b - floor
    stack-a stack-b h0 h1 initial dock - position_type)
  (:init
    (on_top stack-a D) (stacked D floor-a)
    (on_top stack-b floor-b)
    (height stack-a h1) (height stack-b h0)
    (minus_height h1 h0)
    (bigger_than floor-a D) (bigger_than floor-b D)
    (parking dock))
  (:goal (and (on_top stack-b D) (parked R))))
