; an unknown function in the goal
(define (problem trip)
  (:domain rovers)
  (:objects r1 - robot
            a b c - site)
  (:init (in r1 a)
         (road a b)
         (road b c)
         (= (power r1) 100)
         (= (cost a b) 10)
         (= (cost b c) 5))
  (:goal (and (in r1 c)
              (>= (energy r1) 50))))
