; a Latin-1 byte in a name
(define (domain rovérs)
  (:requirements :typing))
