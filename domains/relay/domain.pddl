; Relay: pick-and-place on sites of one level, any object on any free site (no size order).
; GHTP-3's four actions (domains/ghtp3/domain.pddl) with the stacking rule replaced by a site being
; free or holding one object. Nothing says which robot works where: geometry decides.
; The basic vocabulary's fixed facts and the positions come from the scene file.
(define (domain relay)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types
    locatable position position_type roadmap_type - entity
    robot obj - locatable)
  (:constants TI TA PL - roadmap_type)
  (:predicates
    ;; basic vocabulary (relaxed geometry)
    (composed ?rc - robot ?r - robot ?o - obj)
    (belongs-to ?p - position ?x - locatable ?t - roadmap_type)
    (has-purpose ?p - position ?pt - position_type)
    (connection ?p1 ?p2 - position)
    (on ?x - locatable ?p - position)
    ;; purely symbolic part
    (rests ?o - obj ?site - position_type)   ; the object rests on the site
    (free ?site - position_type))            ; nothing rests on the site

  ;; a robot alone moves on its transit roadmap
  (:action TRANSIT
    :parameters (?r - robot ?p1 ?p2 - position)
    :precondition (and (on ?r ?p1) (belongs-to ?p1 ?r TI) (belongs-to ?p2 ?r TI)
                       (not (= ?p1 ?p2)))
    :effect (and (not (on ?r ?p1)) (on ?r ?p2)))

  ;; a robot carrying an object moves on the transfer roadmap of the composition, to a place
  ;; where it can put the object: a grasp of it over a free site
  (:action TRANSFER
    :parameters (?rd - robot ?p1 ?p2 - position ?r - robot ?o - obj ?place - position
                 ?site - position_type)
    :precondition (and (composed ?rd ?r ?o)
                       (on ?rd ?p1) (belongs-to ?p1 ?rd TA) (belongs-to ?p2 ?rd TA)
                       (not (= ?p1 ?p2))
                       (connection ?p2 ?place) (belongs-to ?place ?o PL)
                       (has-purpose ?place ?site) (free ?site))
    :effect (and (not (on ?rd ?p1)) (on ?rd ?p2)))

  ;; take the object resting on a site: the robot and the object compose
  (:action TAKE
    :parameters (?rd - robot ?p3 - position ?r - robot ?p1 - position ?o - obj ?p2 - position
                 ?site - position_type)
    :precondition (and
      (composed ?rd ?r ?o)
      (on ?r ?p1) (on ?o ?p2)
      (belongs-to ?p1 ?r TI) (belongs-to ?p2 ?o PL) (belongs-to ?p3 ?rd TA)
      (connection ?p1 ?p3) (connection ?p3 ?p2)
      (has-purpose ?p2 ?site) (rests ?o ?site))
    :effect (and
      (not (on ?r ?p1)) (not (on ?o ?p2)) (on ?rd ?p3)
      (not (rests ?o ?site)) (free ?site)))

  ;; put the carried object on a free site: the composition splits
  (:action PUT
    :parameters (?rd - robot ?p3 - position ?r - robot ?p1 - position ?o - obj ?p2 - position
                 ?site - position_type)
    :precondition (and
      (composed ?rd ?r ?o)
      (on ?rd ?p3)
      (belongs-to ?p3 ?rd TA) (belongs-to ?p1 ?r TI) (belongs-to ?p2 ?o PL)
      (connection ?p3 ?p1) (connection ?p3 ?p2)
      (has-purpose ?p2 ?site) (free ?site))
    :effect (and
      (not (on ?rd ?p3)) (on ?r ?p1) (on ?o ?p2)
      (rests ?o ?site) (not (free ?site)))))
