; Thesis Sec. 9.5.2 / Fig. 9.6: drive from A to B, a high-resolution picture at B, sent home on ch1,
; with the mission to end before time 107. The plan is predicted to end at 102. Drive it under ActS
; on the terrain situation-a or situation-b (see ../README.md, rover-acts).
(define (problem fig9-6)
  (:domain planetary-rover-acts)
  (:objects r1 - robot a b - site)
  (:init
    (in r1 a)
    (road a b)
    (= (distance a b) 93)            ; the path planner's distance on D_init (metres)
    (= (power r1) 1000)
    (= (memory r1) 8)
    (= (time) 0)                     ; seconds
    (= (memoryc r1) 0) (= (powerc r1) 0) (= (infoloss) 0) (= (comm_cost) 0)
    ; speeds as in the knowledge base (rover/acts.kb, m/s); power per second of driving
    (= (safe_speed r1) 0.5)  (= (safe_cons r1) 2)
    (= (cruise_speed r1) 1)  (= (cruise_cons r1) 3)
    (= (agile_speed r1) 1.5) (= (agile_cons r1) 5)
    (= (bandwidth-ch1 r1) 1) (= (ch1-cons r1) 6.5)
    (= (bandwidth-ch2 r1) 2) (= (ch2-cons r1) 7)
    (= (lr-size r1) 1) (= (hr-size r1) 8)
    ; the attitude ActS samples while driving (the values before the drive)
    (= (pitch r1) 0) (= (roll r1) 0) (= (pitch-derivative r1) 0) (= (roll-derivative r1) 0))
  (:goal (and (info r1 b) (= (memory r1) 8) (< (time) 107))))
