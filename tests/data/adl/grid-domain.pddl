; Tokens on a line grouped by colour: numeric disjunctive goals (x != y) as in IPC-2023 block-grouping.
(define (domain grid)
  (:types token)
  (:functions (x ?t - token) (y ?t - token) (max-x) (max-y))
  (:action right :parameters (?t - token) :precondition (< (x ?t) (max-x)) :effect (increase (x ?t) 1))
  (:action left :parameters (?t - token) :precondition (> (x ?t) 0) :effect (decrease (x ?t) 1))
  (:action up :parameters (?t - token) :precondition (< (y ?t) (max-y)) :effect (increase (y ?t) 1))
  (:action down :parameters (?t - token) :precondition (> (y ?t) 0) :effect (decrease (y ?t) 1)))
