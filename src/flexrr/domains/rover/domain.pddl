; Planetary Rover (thesis App. C.1, Sec. 3.4), corrected into canonical MMA-PDDL.
; See ../README.md for every change made to the thesis listing and why.
(define (domain planetary-rover)
  (:requirements :typing :fluents :multi-modality)
  (:types robot site - object)
  (:predicates
    (in ?r - robot ?l - site)
    (road ?l1 - site ?l2 - site)
    (info ?r - robot ?l - site)
    (infosent ?r - robot ?l - site))
  (:functions
    (distance ?l1 ?l2 - site)
    (roughness ?l1 ?l2 - site)      ; declared in App. C, read by no action
    (comm_cost)
    (time)
    (memory ?r - robot)             ; free memory
    (memoryc ?r - robot)            ; memory holding data not yet sent
    (power ?r - robot)
    (powerc ?r - robot)             ; power consumed so far
    (infoloss)
    (safe_cons ?r - robot)
    (safe_speed ?r - robot)
    (cruise_cons ?r - robot)
    (cruise_speed ?r - robot)
    (agile_cons ?r - robot)
    (agile_speed ?r - robot)
    (bandwidth-ch1 ?r - robot)
    (bandwidth-ch2 ?r - robot)
    (ch1-cons ?r - robot)
    (ch2-cons ?r - robot))

  ; drive: power = consumption per time unit * duration, duration = distance / speed.
  (:action drive
    :parameters (?r - robot ?l1 - site ?l2 - site)
    :precondition (and (in ?r ?l1) (road ?l1 ?l2))
    :effect (and (in ?r ?l2) (not (in ?r ?l1)))
    :modalities
      ((safe
         :precondition (>= (power ?r) (* (safe_cons ?r) (/ (distance ?l1 ?l2) (safe_speed ?r))))
         :effect (and
           (decrease (power ?r) (* (safe_cons ?r) (/ (distance ?l1 ?l2) (safe_speed ?r))))
           (increase (powerc ?r) (* (safe_cons ?r) (/ (distance ?l1 ?l2) (safe_speed ?r))))
           (increase (time) (/ (distance ?l1 ?l2) (safe_speed ?r)))))
       (cruise
         :precondition (>= (power ?r) (* (cruise_cons ?r) (/ (distance ?l1 ?l2) (cruise_speed ?r))))
         :effect (and
           (decrease (power ?r) (* (cruise_cons ?r) (/ (distance ?l1 ?l2) (cruise_speed ?r))))
           (increase (powerc ?r) (* (cruise_cons ?r) (/ (distance ?l1 ?l2) (cruise_speed ?r))))
           (increase (time) (/ (distance ?l1 ?l2) (cruise_speed ?r)))))
       (agile
         :precondition (>= (power ?r) (* (agile_cons ?r) (/ (distance ?l1 ?l2) (agile_speed ?r))))
         :effect (and
           (decrease (power ?r) (* (agile_cons ?r) (/ (distance ?l1 ?l2) (agile_speed ?r))))
           (increase (powerc ?r) (* (agile_cons ?r) (/ (distance ?l1 ?l2) (agile_speed ?r))))
           (increase (time) (/ (distance ?l1 ?l2) (agile_speed ?r)))))))

  ; take picture: low resolution uses 1 memory unit and loses more information.
  (:action tp
    :parameters (?r - robot ?l1 - site)
    :precondition (in ?r ?l1)
    :effect (and (info ?r ?l1) (increase (time) 1))
    :modalities
      ((lr
         :precondition (>= (memory ?r) 1)
         :effect (and (increase (memoryc ?r) 1) (decrease (memory ?r) 1) (increase (infoloss) 3)))
       (hr
         :precondition (>= (memory ?r) 2)
         :effect (and (increase (memoryc ?r) 2) (decrease (memory ?r) 2) (increase (infoloss) 1)))))

  ; communicate: send all stored data; duration = data / bandwidth.
  ; The stored data is freed: memory grows by memoryc (read before the action)
  ; and memoryc becomes 0 (PDDL 2.1: every effect reads the state before it).
  (:action comm
    :parameters (?r - robot ?l1 - site)
    :precondition (and (in ?r ?l1) (> (memoryc ?r) 0))
    :effect (and (infosent ?r ?l1)
                 (increase (memory ?r) (memoryc ?r))
                 (assign (memoryc ?r) 0))
    :modalities
      ((ch1
         :precondition (>= (power ?r) (* (ch1-cons ?r) (/ (memoryc ?r) (bandwidth-ch1 ?r))))
         :effect (and
           (increase (time) (/ (memoryc ?r) (bandwidth-ch1 ?r)))
           (decrease (power ?r) (* (ch1-cons ?r) (/ (memoryc ?r) (bandwidth-ch1 ?r))))
           (increase (powerc ?r) (* (ch1-cons ?r) (/ (memoryc ?r) (bandwidth-ch1 ?r))))
           (increase (comm_cost) 1)))
       (ch2
         :precondition (>= (power ?r) (* (ch2-cons ?r) (/ (memoryc ?r) (bandwidth-ch2 ?r))))
         :effect (and
           (increase (time) (/ (memoryc ?r) (bandwidth-ch2 ?r)))
           (decrease (power ?r) (* (ch2-cons ?r) (/ (memoryc ?r) (bandwidth-ch2 ?r))))
           (increase (powerc ?r) (* (ch2-cons ?r) (/ (memoryc ?r) (bandwidth-ch2 ?r))))
           (increase (comm_cost) 3))))))
