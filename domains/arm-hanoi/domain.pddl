; Geometric Hanoi Tower (GHTP), after Cambon, Gravot, Alami (ECAI 2004), section 3.2.
; The basic vocabulary (composed, belongs-to, has-purpose, connection, on) is aSyMov's: its fixed
; facts and the position objects are derived from the scene file; write only the symbolic facts.
(define (domain ghtp)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types
    locatable position position_type roadmap_type - entity
    robot support - locatable
    obj floor - support)
  (:constants TI TA PL - roadmap_type)
  (:predicates
    ;; basic vocabulary (relaxed geometry)
    (composed ?rc - robot ?r - robot ?o - obj)
    (belongs-to ?p - position ?x - locatable ?t - roadmap_type)
    (has-purpose ?p - position ?pt - position_type)
    (connection ?p1 ?p2 - position)
    (on ?x - locatable ?p - position)
    ;; purely symbolic part
    (bigger_than ?d1 - support ?d2 - obj)
    (on_top ?stack - position_type ?d - support)
    (stacked ?d1 - obj ?d2 - support)
    (height ?stack ?h - position_type)
    (minus_height ?h_plus ?h - position_type))

  ;; a robot alone moves on its transit roadmap
  (:action TRANSIT
    :parameters (?r - robot ?p1 ?p2 - position)
    :precondition (and (on ?r ?p1) (belongs-to ?p1 ?r TI) (belongs-to ?p2 ?r TI)
                       (not (= ?p1 ?p2)))
    :effect (and (not (on ?r ?p1)) (on ?r ?p2)))

  ;; a robot carrying a disk moves on the transfer roadmap of the composition, to a place where
  ;; it can put the disk: above the top of a stack whose top disk is bigger
  (:action TRANSFER
    :parameters (?rd - robot ?p1 ?p2 - position ?r - robot ?d1 - obj ?place - position
                 ?stack - position_type ?d2 - support ?h ?h_plus - position_type)
    :precondition (and (composed ?rd ?r ?d1)
                       (on ?rd ?p1) (belongs-to ?p1 ?rd TA) (belongs-to ?p2 ?rd TA)
                       (not (= ?p1 ?p2))
                       (connection ?p2 ?place) (belongs-to ?place ?d1 PL)
                       (has-purpose ?place ?stack) (has-purpose ?place ?h_plus)
                       (on_top ?stack ?d2) (bigger_than ?d2 ?d1)
                       (height ?stack ?h) (minus_height ?h_plus ?h))
    :effect (and (not (on ?rd ?p1)) (on ?rd ?p2)))

  ;; take the top disk of a stack: the robot and the disk compose
  (:action TAKE_FROM
    :parameters (?rd - robot ?p3 - position ?r - robot ?p1 - position ?d1 - obj ?p2 - position
                 ?stack - position_type ?d2 - support ?h ?h_minus - position_type)
    :precondition (and
      (composed ?rd ?r ?d1)
      (on ?r ?p1) (on ?d1 ?p2)
      (belongs-to ?p1 ?r TI) (belongs-to ?p2 ?d1 PL) (belongs-to ?p3 ?rd TA)
      (connection ?p1 ?p3) (connection ?p3 ?p2)
      (has-purpose ?p2 ?stack) (has-purpose ?p2 ?h)
      (on_top ?stack ?d1) (stacked ?d1 ?d2)
      (height ?stack ?h) (minus_height ?h ?h_minus))
    :effect (and
      (not (on ?r ?p1)) (not (on ?d1 ?p2)) (on ?rd ?p3) (not (stacked ?d1 ?d2))
      (not (on_top ?stack ?d1)) (on_top ?stack ?d2)
      (not (height ?stack ?h)) (height ?stack ?h_minus)))

  ;; the paper's STACK_ON: put the carried disk on top of a stack, onto a bigger one
  (:action STACK_ON
    :parameters (?rd - robot ?p3 - position ?r - robot ?p1 - position ?d1 - obj ?p2 - position
                 ?stack - position_type ?d2 - support ?h ?h_plus - position_type)
    :precondition (and
      (composed ?rd ?r ?d1)
      (on ?rd ?p3)
      (belongs-to ?p3 ?rd TA) (belongs-to ?p1 ?r TI) (belongs-to ?p2 ?d1 PL)
      (connection ?p3 ?p1) (connection ?p3 ?p2)
      (has-purpose ?p2 ?h_plus) (has-purpose ?p2 ?stack)
      (bigger_than ?d2 ?d1) (on_top ?stack ?d2)
      (height ?stack ?h) (minus_height ?h_plus ?h))
    :effect (and
      (not (on ?rd ?p3)) (on ?r ?p1) (on ?d1 ?p2) (stacked ?d1 ?d2)
      (not (on_top ?stack ?d2)) (on_top ?stack ?d1)
      (not (height ?stack ?h)) (height ?stack ?h_plus))))
