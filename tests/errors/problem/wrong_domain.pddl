; a problem for another domain: its name is only a warning, its types are the error
(define (problem trip)
  (:domain zeno)
  (:objects p1 - aircraft
            a b - city)
  (:init (at p1 a)
         (= (fuel p1) 100))
  (:goal (at p1 b)))
