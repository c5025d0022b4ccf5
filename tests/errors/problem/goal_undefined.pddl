; (power r1) is undefined and the (empty) plan never sets it; the goal reads it
(define (problem trip)
  (:domain rovers)
  (:objects r1 - robot
            a b c - site)
  (:init (in r1 a)
         (road a b)
         (road b c)
         (= (cost a b) 10)
         (= (cost b c) 5))
  (:goal (and (in r1 a)
              (>= (power r1) 50))))
