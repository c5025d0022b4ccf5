; A numeric briefcase world: conditional and universal effects (written for flexrr's tests).
(define (domain briefcase)
  (:requirements :typing :adl :numeric-fluents)
  (:types place item - object)
  (:constants home - place)
  (:predicates (case-at ?p - place) (at ?i - item ?p - place) (in ?i - item) (visited ?p - place))
  (:functions (moves) (load) (weight ?i - item) (wear))
  (:action move
   :parameters (?from ?to - place)
   :precondition (and (case-at ?from) (not (= ?from ?to)))
   :effect (and (case-at ?to) (not (case-at ?from)) (visited ?to) (increase (moves) 1)
                (forall (?i - item) (when (in ?i) (and (at ?i ?to) (not (at ?i ?from)))))
                (when (> (load) 2) (increase (wear) (load)))
                (when (and (visited ?to) (not (= ?to home))) (increase (wear) 1))))
  (:action put-in
   :parameters (?i - item ?p - place)
   :precondition (and (at ?i ?p) (case-at ?p) (not (in ?i)) (<= (+ (load) (weight ?i)) 4))
   :effect (and (in ?i) (increase (load) (weight ?i))))
  (:action take-out
   :parameters (?i - item)
   :precondition (in ?i)
   :effect (and (not (in ?i)) (decrease (load) (weight ?i))))
  (:action empty-case
   :parameters (?p - place)
   :precondition (and (case-at ?p) (exists (?i - item) (in ?i)))
   :effect (and (forall (?i - item) (not (in ?i))) (assign (load) 0))))
