; GHTP-3 instance (1) with a battery of 60 m of driving. The 28-action plan's 14 motions drive about
; 48-49 m along the trajectories the search measures (roadmap paths with their detours cut): it
; must keep to trajectories it can pay for (it rejects those that would run the battery below
; zero). Scene: ../battery/scene.yaml.
(define (problem ghtp3-battery-length)
  (:domain ghtp-battery-length)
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
    (bigger_than floor-3 S) (bigger_than floor-3 M) (bigger_than floor-3 B)
    (= (battery R) 60) (= (capacity R) 60))
  (:goal (and (on_top stack-3 S) (height stack-3 h3)))
  (:metric minimize (total-time)))
