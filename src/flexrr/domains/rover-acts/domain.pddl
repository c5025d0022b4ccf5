; Planetary Rover with a durative, supervised drive (thesis Ch. 9, Fig. 9.1): the rover domain of
; App. C.1 (../rover/domain.pddl, unchanged) plus the drive's over-all invariant on the rover's
; attitude, and picture sizes as fluents (the Sec. 9.5.2 example needs a large high-resolution image).
; See ../README.md (rover-acts) for the differences.
(define (domain planetary-rover-acts)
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
    (ch2-cons ?r - robot)
    (lr-size ?r - robot)            ; memory units of a low / high resolution picture
    (hr-size ?r - robot)
    ; the rover's attitude, sampled while it drives (degrees, degrees per second): status
    ; variables of ActS (acts.kb), read only by the drive's over-all invariant
    (pitch ?r - robot)
    (roll ?r - robot)
    (pitch-derivative ?r - robot)
    (roll-derivative ?r - robot))

  ; drive: power = consumption per time unit * duration, duration = distance / speed.
  (:action drive
    :parameters (?r - robot ?l1 - site ?l2 - site)
    :precondition (and (in ?r ?l1) (road ?l1 ?l2))
    ; Fig. 9.1, with both sides of each bound: |pitch|, |roll| <= 30 deg, |d pitch|, |d roll| <= 5 deg/s
    :condition (over all (and (<= (pitch ?r) 30) (>= (pitch ?r) -30)
                              (<= (roll ?r) 30) (>= (roll ?r) -30)
                              (<= (pitch-derivative ?r) 5) (>= (pitch-derivative ?r) -5)
                              (<= (roll-derivative ?r) 5) (>= (roll-derivative ?r) -5)))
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

  ; take picture: a low resolution picture takes lr-size memory units and loses more information.
  (:action tp
    :parameters (?r - robot ?l1 - site)
    :precondition (in ?r ?l1)
    :effect (and (info ?r ?l1) (increase (time) 1))
    :modalities
      ((lr
         :precondition (>= (memory ?r) (lr-size ?r))
         :effect (and (increase (memoryc ?r) (lr-size ?r)) (decrease (memory ?r) (lr-size ?r)) (increase (infoloss) 3)))
       (hr
         :precondition (>= (memory ?r) (hr-size ?r))
         :effect (and (increase (memoryc ?r) (hr-size ?r)) (decrease (memory ?r) (hr-size ?r)) (increase (infoloss) 1)))))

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
