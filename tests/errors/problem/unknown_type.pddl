; an object of an unknown type
(define (problem trip)
  (:domain rovers)
  (:objects r1 - rover
            a b c - site)
  (:init (in r1 a)
         (road a b)
         (road b c)
         (= (power r1) 100)
         (= (cost a b) 10)
         (= (cost b c) 5))
  (:goal (and (in r1 c)
              (>= (power r1) 50))))
