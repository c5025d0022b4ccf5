; DriverLog-MMA (thesis App. C.3), corrected into canonical MMA-PDDL.
; See ../README.md for every change made to the thesis listing and why.
(define (domain driverlog)
  (:requirements :typing :fluents :multi-modality)
  (:types location locatable - object
          driver truck obj - locatable)
  (:predicates
    (pos ?obj - locatable ?loc - location)
    (in ?obj1 - obj ?obj2 - truck)
    (driving ?d - driver ?v - truck)
    (link ?x ?y - location)
    (path ?x ?y - location)
    (empty ?v - truck))
  (:functions
    (time-to-walk ?l1 ?l2 - location)
    (time-to-drive-fast ?l1 ?l2 - location)
    (time-to-drive-normal ?l1 ?l2 - location)
    (fuel-used)
    (time-spent)
    (fuel-per-minute-fast ?t - truck)
    (fuel-per-minute-normal ?t - truck)
    (load ?t - truck)
    (capacity ?t - truck))

  ; Loading makes the truck heavier: both fuel rates grow by the new load,
  ; written (+ (load ?truck) 1) because every effect reads the old load.
  ; normal loading is quicker but only allowed while the truck is less than half full.
  (:action loadtruck
    :parameters (?obj - obj ?truck - truck ?loc - location)
    :precondition (and (pos ?truck ?loc) (pos ?obj ?loc) (empty ?truck))
    :effect (and (not (pos ?obj ?loc)) (in ?obj ?truck)
                 (increase (load ?truck) 1)
                 (increase (fuel-per-minute-fast ?truck) (+ (load ?truck) 1))
                 (increase (fuel-per-minute-normal ?truck) (+ (load ?truck) 1)))
    :modalities
      ((safe
         :precondition (< (load ?truck) (capacity ?truck))
         :effect (increase (time-spent) 4))
       (normal
         :precondition (< (load ?truck) (/ (capacity ?truck) 2))
         :effect (increase (time-spent) 2))))

  ; Unloading undoes loadtruck: the rates drop by the old load.
  (:action unloadtruck
    :parameters (?obj - obj ?truck - truck ?loc - location)
    :precondition (and (pos ?truck ?loc) (in ?obj ?truck) (empty ?truck))
    :effect (and (not (in ?obj ?truck)) (pos ?obj ?loc)
                 (decrease (load ?truck) 1)
                 (decrease (fuel-per-minute-fast ?truck) (load ?truck))
                 (decrease (fuel-per-minute-normal ?truck) (load ?truck))
                 (increase (time-spent) 2)))

  (:action boardtruck
    :parameters (?driver - driver ?truck - truck ?loc - location)
    :precondition (and (pos ?truck ?loc) (pos ?driver ?loc) (empty ?truck))
    :effect (and (not (pos ?driver ?loc)) (driving ?driver ?truck) (not (empty ?truck))
                 (increase (time-spent) 1)))

  (:action disembarktruck
    :parameters (?driver - driver ?truck - truck ?loc - location)
    :precondition (and (pos ?truck ?loc) (driving ?driver ?truck))
    :effect (and (not (driving ?driver ?truck)) (pos ?driver ?loc) (empty ?truck)
                 (increase (time-spent) 1)))

  (:action drivetruck
    :parameters (?truck - truck ?loc-from - location ?loc-to - location ?driver - driver)
    :precondition (and (pos ?truck ?loc-from) (driving ?driver ?truck) (link ?loc-from ?loc-to))
    :effect (and (not (pos ?truck ?loc-from)) (pos ?truck ?loc-to))
    :modalities
      ((normal
         :effect (and
           (increase (fuel-used) (* (fuel-per-minute-normal ?truck) (time-to-drive-normal ?loc-from ?loc-to)))
           (increase (time-spent) (time-to-drive-normal ?loc-from ?loc-to))))
       (fast
         :effect (and
           (increase (fuel-used) (* (fuel-per-minute-fast ?truck) (time-to-drive-fast ?loc-from ?loc-to)))
           (increase (time-spent) (time-to-drive-fast ?loc-from ?loc-to))))))

  (:action walk
    :parameters (?driver - driver ?loc-from - location ?loc-to - location)
    :precondition (and (pos ?driver ?loc-from) (path ?loc-from ?loc-to))
    :effect (and (not (pos ?driver ?loc-from)) (pos ?driver ?loc-to)
                 (increase (time-spent) (time-to-walk ?loc-from ?loc-to)))))
