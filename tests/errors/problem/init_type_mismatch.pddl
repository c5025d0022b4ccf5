; a robot where a site is expected
(define (problem trip)
  (:domain rovers)
  (:objects r1 - robot
            a b c - site)
  (:init (in r1 a)
         (road a r1)
         (road b c)
         (= (power r1) 100)
         (= (cost a b) 10)
         (= (cost b c) 5))
  (:goal (and (in r1 c)
              (>= (power r1) 50))))
