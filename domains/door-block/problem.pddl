; Door-block: the disk D stands in the only door of a wall between the robot and the dock; the robot
; must take D out of the door (onto stack-aside) before it can drive through and park at the dock.
; Domain: domains/doorway/domain.pddl (GHTP's actions plus PARK). The robot, the disk and all
; positions come from the scene file (domains/door-block/scene.yaml).
(define (problem door-block)
  (:domain ghtp-park)
  (:objects
    R - robot
    D - obj
    floor-door floor-aside - floor
    stack-door stack-aside h0 h1 initial dock - position_type)
  (:init
    (on_top stack-door D) (stacked D floor-door)
    (on_top stack-aside floor-aside)
    (height stack-door h1) (height stack-aside h0)
    (minus_height h1 h0)
    (bigger_than floor-door D) (bigger_than floor-aside D)
    (parking dock))
  (:goal (parked R)))
