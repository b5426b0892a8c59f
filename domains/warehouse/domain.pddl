; Warehouse: fork-lifts carry drums between single-drum slots (shelves, staging, dock).
; Basic vocabulary per docs/pddl-vocabulary.md; everything else is symbolic.
(define (domain warehouse)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types
    locatable position position_type roadmap_type - entity
    robot drum - locatable)
  (:constants TI TA PL - roadmap_type dock storage - position_type)
  (:predicates
    (composed ?rc - robot ?r - robot ?o - drum)
    (belongs-to ?p - position ?x - locatable ?t - roadmap_type)
    (has-purpose ?p - position ?pt - position_type)
    (connection ?p1 ?p2 - position)
    (on ?x - locatable ?p - position)
    (rests ?b - drum ?slot - position_type)
    (free ?slot - position_type)
    (delivered ?b - drum))

  (:action DRIVE
    :parameters (?r - robot ?from ?to - position)
    :precondition (and (on ?r ?from) (belongs-to ?from ?r TI) (belongs-to ?to ?r TI)
                       (not (= ?from ?to)))
    :effect (and (not (on ?r ?from)) (on ?r ?to)))

  (:action HAUL
    :parameters (?rb - robot ?from ?to - position ?r - robot ?b - drum ?place - position
                 ?slot - position_type)
    :precondition (and (composed ?rb ?r ?b)
                       (on ?rb ?from) (belongs-to ?from ?rb TA) (belongs-to ?to ?rb TA)
                       (not (= ?from ?to))
                       (connection ?to ?place) (belongs-to ?place ?b PL)
                       (has-purpose ?place ?slot) (free ?slot))
    :effect (and (not (on ?rb ?from)) (on ?rb ?to)))

  (:action PICK
    :parameters (?rb - robot ?g - position ?r - robot ?p - position ?b - drum ?spot - position
                 ?slot - position_type)
    :precondition (and (composed ?rb ?r ?b)
                       (on ?r ?p) (on ?b ?spot)
                       (belongs-to ?p ?r TI) (belongs-to ?spot ?b PL) (belongs-to ?g ?rb TA)
                       (connection ?p ?g) (connection ?g ?spot)
                       (has-purpose ?spot ?slot) (rests ?b ?slot))
    :effect (and (not (on ?r ?p)) (not (on ?b ?spot)) (on ?rb ?g)
                 (not (rests ?b ?slot)) (free ?slot) (not (delivered ?b))))

  ;; set a drum down on a storage slot (shelf or staging)
  (:action SET_DOWN
    :parameters (?rb - robot ?g - position ?r - robot ?p - position ?b - drum ?spot - position
                 ?slot - position_type)
    :precondition (and (composed ?rb ?r ?b) (on ?rb ?g)
                       (belongs-to ?g ?rb TA) (belongs-to ?p ?r TI) (belongs-to ?spot ?b PL)
                       (connection ?g ?p) (connection ?g ?spot)
                       (has-purpose ?spot ?slot) (has-purpose ?spot storage) (free ?slot))
    :effect (and (not (on ?rb ?g)) (on ?r ?p) (on ?b ?spot)
                 (rests ?b ?slot) (not (free ?slot))))

  ;; unload a drum on a dock slot: it counts as delivered
  (:action UNLOAD
    :parameters (?rb - robot ?g - position ?r - robot ?p - position ?b - drum ?spot - position
                 ?slot - position_type)
    :precondition (and (composed ?rb ?r ?b) (on ?rb ?g)
                       (belongs-to ?g ?rb TA) (belongs-to ?p ?r TI) (belongs-to ?spot ?b PL)
                       (connection ?g ?p) (connection ?g ?spot)
                       (has-purpose ?spot ?slot) (has-purpose ?spot dock) (free ?slot))
    :effect (and (not (on ?rb ?g)) (on ?r ?p) (on ?b ?spot)
                 (rests ?b ?slot) (not (free ?slot)) (delivered ?b))))
