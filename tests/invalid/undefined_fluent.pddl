; (power r1) is never defined; the first step reads it
(define (problem trip)
  (:domain rovers)
  (:objects r1 - robot
            a b c - site)
  (:init (in r1 a)
         (road a b)
         (road b c)
         (= (cost a b) 10)
         (= (cost b c) 5))
  (:goal (and (in r1 c)
              (>= (power r1) 50))))
