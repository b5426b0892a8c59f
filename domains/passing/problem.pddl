; Passing: R2 brings the disk D through a narrow door; R, shut in a room by D, must then pass the
; same door to park at the dock. Robots, positions and basic facts come from the scene file.
(define (problem passing)
  (:domain ghtp-park)
  (:objects
    R R2 - robot
    D - obj
    floor-a floor-c - floor
    stack-a stack-c h0 h1 initial dock - position_type)
  (:init
    (on_top stack-a D) (stacked D floor-a)
    (on_top stack-c floor-c)
    (height stack-a h1) (height stack-c h0)
    (minus_height h1 h0)
    (bigger_than floor-a D) (bigger_than floor-c D)
    (parking dock))
  (:goal (and (on_top stack-c D) (parked R))))
