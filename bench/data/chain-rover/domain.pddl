; The chain rover of bench/kernel_monitoring.py: a line of sites joined by roads,
; a drive between neighbours in three modalities (safe, cruise, agile: more power,
; less time) and a look in two (lr, hr: more power, more data).
(define (domain chain-rover)
 (:requirements :typing :fluents)
 (:types site)
 (:predicates (at ?s - site) (road ?a ?b - site) (seen ?s - site))
 (:functions (power) (time) (data) (dist ?a ?b - site))
 (:action drive
  :parameters (?a ?b - site)
  :precondition (and (at ?a) (road ?a ?b))
  :effect (and (at ?b) (not (at ?a)))
  :modalities
   ((safe :precondition (>= (power) (* 1 (dist ?a ?b)))
          :effect (and (decrease (power) (* 1 (dist ?a ?b))) (increase (time) (* 3 (dist ?a ?b)))))
    (cruise :precondition (>= (power) (* 2 (dist ?a ?b)))
          :effect (and (decrease (power) (* 2 (dist ?a ?b))) (increase (time) (* 2 (dist ?a ?b)))))
    (agile :precondition (>= (power) (* 4 (dist ?a ?b)))
          :effect (and (decrease (power) (* 4 (dist ?a ?b))) (increase (time) (dist ?a ?b))))))
 (:action look
  :parameters (?s - site)
  :precondition (at ?s)
  :effect (seen ?s)
  :modalities
   ((lr :precondition (>= (power) 1) :effect (and (decrease (power) 1) (increase (data) 1) (increase (time) 1)))
    (hr :precondition (>= (power) 3) :effect (and (decrease (power) 3) (increase (data) 3) (increase (time) 1))))))
