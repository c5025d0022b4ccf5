; ZenoTravel-MMA (thesis App. C.2, Fig. 3.5), corrected into canonical MMA-PDDL.
; See ../README.md for every change made to the thesis listing and why.
(define (domain zeno-travel)
  (:requirements :typing :fluents :multi-modality)
  (:types locatable city - object
          aircraft person - locatable)
  (:predicates
    (located ?x - locatable ?c - city)
    (in ?p - person ?a - aircraft))
  (:functions
    (fuel ?a - aircraft)
    (distance ?c1 - city ?c2 - city)
    (cruise-burn ?a - aircraft)
    (zoom-burn ?a - aircraft)
    (inv-cruise-speed ?a - aircraft)
    (inv-zoom-speed ?a - aircraft)
    (capacity ?a - aircraft)
    (total-fuel-used)
    (onboard ?a - aircraft)
    (zoom-limit ?a - aircraft)      ; declared in App. C, read by no action
    (time-spent)
    (cost))

  ; express boarding is faster and costlier than normal boarding
  (:action board
    :parameters (?p - person ?a - aircraft ?c - city)
    :precondition (and (located ?p ?c) (located ?a ?c))
    :effect (and (not (located ?p ?c)) (in ?p ?a) (increase (onboard ?a) 1))
    :modalities
      ((normal :effect (and (increase (time-spent) 240) (increase (cost) 1)))
       (express :effect (and (increase (time-spent) 120) (increase (cost) 4)))))

  (:action debark
    :parameters (?p - person ?a - aircraft ?c - city)
    :precondition (and (in ?p ?a) (located ?a ?c))
    :effect (and (not (in ?p ?a)) (located ?p ?c) (decrease (onboard ?a) 1))
    :modalities
      ((normal :effect (and (increase (time-spent) 240) (increase (cost) 1)))
       (express :effect (and (increase (time-spent) 120) (increase (cost) 4)))))

  ; zoom is faster and burns more fuel than cruise
  (:action fly
    :parameters (?a - aircraft ?c1 ?c2 - city)
    :precondition (located ?a ?c1)
    :effect (and (not (located ?a ?c1)) (located ?a ?c2))
    :modalities
      ((cruise
         :precondition (>= (fuel ?a) (* (distance ?c1 ?c2) (cruise-burn ?a)))
         :effect (and
           (increase (total-fuel-used) (* (distance ?c1 ?c2) (cruise-burn ?a)))
           (decrease (fuel ?a) (* (distance ?c1 ?c2) (cruise-burn ?a)))
           (increase (time-spent) (* (distance ?c1 ?c2) (inv-cruise-speed ?a)))))
       (zoom
         :precondition (>= (fuel ?a) (* (distance ?c1 ?c2) (zoom-burn ?a)))
         :effect (and
           (increase (total-fuel-used) (* (distance ?c1 ?c2) (zoom-burn ?a)))
           (decrease (fuel ?a) (* (distance ?c1 ?c2) (zoom-burn ?a)))
           (increase (time-spent) (* (distance ?c1 ?c2) (inv-zoom-speed ?a)))))))

  ; one modality: its numeric parts are written as the action's own
  (:action refuel
    :parameters (?a - aircraft ?c - city)
    :precondition (and (> (capacity ?a) (fuel ?a)) (located ?a ?c))
    :effect (and (assign (fuel ?a) (capacity ?a)) (increase (time-spent) 900))))
