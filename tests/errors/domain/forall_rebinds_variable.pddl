; a universal precondition that binds a parameter of the action again
(define (domain rovers)
  (:requirements :typing :fluents :negative-preconditions)
  (:types robot site - object)
  (:predicates (in ?r - robot ?s - site)
               (road ?from ?to - site))
  (:functions (power ?r - robot)
              (cost ?from ?to - site))
  (:action drive
   :parameters (?r - robot ?from ?to - site)
   :precondition (and (in ?r ?from) (road ?from ?to))
   :effect (and (in ?r ?to) (not (in ?r ?from)))
   :modalities
     ((safe :precondition (>= (power ?r) (cost ?from ?to))
            :effect (decrease (power ?r) (cost ?from ?to)))
      (cruise :precondition (>= (power ?r) (* 2 (cost ?from ?to)))
              :effect (decrease (power ?r) (* 2 (cost ?from ?to))))))
  (:action recharge
   :parameters (?r - robot ?s - site)
   :precondition (forall (?s - site) (road ?s ?s))
   :effect (increase (power ?r) 5)))
