; A small DriverLog-MMA problem: the driver walks to the depot, takes the truck
; through s1 to s2 delivering two packages, and drives the truck back.
; The time goal needs the s1->s2 drive fast; the fuel goal forbids driving
; every leg fast.
(define (problem example)
  (:domain driverlog)
  (:objects s0 s1 s2 p01 - location
            d1 - driver
            t1 - truck
            o1 o2 - obj)
  (:init
    (pos d1 s1) (pos t1 s0) (empty t1)
    (pos o1 s0) (pos o2 s1)
    (link s0 s1) (link s1 s0) (link s1 s2) (link s2 s1) (link s0 s2) (link s2 s0)
    (path s1 p01) (path p01 s1) (path s0 p01) (path p01 s0)
    (= (time-to-walk s1 p01) 8) (= (time-to-walk p01 s1) 8)
    (= (time-to-walk s0 p01) 12) (= (time-to-walk p01 s0) 12)
    (= (time-to-drive-normal s0 s1) 10) (= (time-to-drive-normal s1 s0) 10)
    (= (time-to-drive-normal s1 s2) 12) (= (time-to-drive-normal s2 s1) 12)
    (= (time-to-drive-normal s0 s2) 15) (= (time-to-drive-normal s2 s0) 15)
    (= (time-to-drive-fast s0 s1) 6) (= (time-to-drive-fast s1 s0) 6)
    (= (time-to-drive-fast s1 s2) 8) (= (time-to-drive-fast s2 s1) 8)
    (= (time-to-drive-fast s0 s2) 9) (= (time-to-drive-fast s2 s0) 9)
    (= (fuel-per-minute-normal t1) 2)
    (= (fuel-per-minute-fast t1) 6)
    (= (load t1) 0)
    (= (capacity t1) 4)
    (= (fuel-used) 0)
    (= (time-spent) 0))
  (:goal (and (pos o1 s2) (pos o2 s2) (pos t1 s0) (pos d1 s0)
              (< (time-spent) 70)
              (< (fuel-used) 160))))
