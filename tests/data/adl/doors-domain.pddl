; Rooms, doors and keys: or, imply, exists, forall and negated compound preconditions (flexrr's tests).
(define (domain doors)
  (:requirements :typing :adl :numeric-fluents)
  (:types room key)
  (:predicates (at ?r - room) (link ?a ?b - room) (open ?a ?b - room) (has ?k - key)
               (fits ?k - key ?a ?b - room) (lit ?r - room) (alarm))
  (:functions (energy) (cost ?a ?b - room) (keys-held))
  (:action go
   :parameters (?a ?b - room)
   :precondition (and (at ?a) (link ?a ?b)
                      (or (open ?a ?b) (open ?b ?a))
                      (imply (not (lit ?b)) (>= (energy) 2))
                      (not (and (alarm) (< (energy) 5))))
   :effect (and (at ?b) (not (at ?a)) (decrease (energy) (cost ?a ?b))))
  (:action unlock
   :parameters (?a ?b - room)
   :precondition (and (at ?a) (link ?a ?b) (not (open ?a ?b))
                      (exists (?k - key) (and (has ?k) (or (fits ?k ?a ?b) (fits ?k ?b ?a)))))
   :effect (and (open ?a ?b) (alarm)))
  (:action take
   :parameters (?k - key ?r - room)
   :precondition (and (at ?r) (not (has ?k)) (< (keys-held) 2))
   :effect (and (has ?k) (increase (keys-held) 1)))
  (:action drop
   :parameters (?k - key)
   :precondition (has ?k)
   :effect (and (not (has ?k)) (decrease (keys-held) 1)))
  (:action light
   :parameters (?r - room)
   :precondition (and (at ?r) (not (lit ?r)) (forall (?k - key) (not (has ?k))) (not (= (energy) 0)))
   :effect (and (lit ?r) (decrease (energy) 1)))
  (:action reset
   :parameters ()
   :precondition (and (alarm) (forall (?r - room) (imply (at ?r) (lit ?r))))
   :effect (and (not (alarm)) (increase (energy) 3))))
