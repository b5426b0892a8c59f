; One unit of fuel per move: relaxed reachability says the goal is reachable, search proves not.
(define (domain oneway)
  (:requirements :strips)
  (:predicates (at ?x) (link ?x ?y) (visited ?x) (fuel))
  (:action go
    :parameters (?x ?y)
    :precondition (and (at ?x) (link ?x ?y) (fuel))
    :effect (and (at ?y) (visited ?y) (not (at ?x)) (not (fuel)))))
