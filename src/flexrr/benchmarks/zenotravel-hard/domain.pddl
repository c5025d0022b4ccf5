; ZenoTravel "hard" (thesis §8.5): the IPC-2002 numeric ZenoTravel domain
; (zenotravel-numeric/domain.pddl, unchanged otherwise) in which an aircraft can
; refuel only in a city with a refuel station, (station ?c). The problems are the
; IPC-2002 ones with (station ...) facts added to their :init (flexrr.experiment.jobs
; and bench/kernel_replanning.py add them programmatically).
(define (domain zeno-travel)
(:requirements :typing :fluents)
(:types aircraft person city - object)
(:predicates (at ?x - (either person aircraft) ?c - city)
             (in ?p - person ?a - aircraft)
             (station ?c - city))
(:functions (fuel ?a - aircraft)
            (distance ?c1 - city ?c2 - city)
            (slow-burn ?a - aircraft)
            (fast-burn ?a - aircraft)
            (capacity ?a - aircraft)
            (total-fuel-used)
            (onboard ?a - aircraft)
            (zoom-limit ?a - aircraft))

(:action board
 :parameters (?p - person ?a - aircraft ?c - city)
 :precondition (and (at ?p ?c) (at ?a ?c))
 :effect (and (not (at ?p ?c)) (in ?p ?a) (increase (onboard ?a) 1)))

(:action debark
 :parameters (?p - person ?a - aircraft ?c - city)
 :precondition (and (in ?p ?a) (at ?a ?c))
 :effect (and (not (in ?p ?a)) (at ?p ?c) (decrease (onboard ?a) 1)))

(:action fly
 :parameters (?a - aircraft ?c1 ?c2 - city)
 :precondition (and (at ?a ?c1)
                    (>= (fuel ?a) (* (distance ?c1 ?c2) (slow-burn ?a))))
 :effect (and (not (at ?a ?c1))
              (at ?a ?c2)
              (increase (total-fuel-used) (* (distance ?c1 ?c2) (slow-burn ?a)))
              (decrease (fuel ?a) (* (distance ?c1 ?c2) (slow-burn ?a)))))

(:action zoom
 :parameters (?a - aircraft ?c1 ?c2 - city)
 :precondition (and (at ?a ?c1)
                    (>= (fuel ?a) (* (distance ?c1 ?c2) (fast-burn ?a)))
                    (<= (onboard ?a) (zoom-limit ?a)))
 :effect (and (not (at ?a ?c1))
              (at ?a ?c2)
              (increase (total-fuel-used) (* (distance ?c1 ?c2) (fast-burn ?a)))
              (decrease (fuel ?a) (* (distance ?c1 ?c2) (fast-burn ?a)))))

(:action refuel
 :parameters (?a - aircraft ?c - city)
 :precondition (and (> (capacity ?a) (fuel ?a))
                    (at ?a ?c)
                    (station ?c))
 :effect (and (assign (fuel ?a) (capacity ?a))))
)
