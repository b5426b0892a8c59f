; Two fork-lifts (F2 starts in the west room, beside the alcove), three drums. DRUM-B sits deep in a dead-end alcove whose mouth DRUM-A blocks;
; DRUM-C is on an open shelf. Deliver B and C to the two dock slots (east room, through the door).
; The dock has only two slots, so A must go to staging (or stay) -- geometry forces A out first.
(define (problem warehouse-two)
  (:domain warehouse)
  (:objects
    F1 F2 - robot
    DRUM-A DRUM-B DRUM-C - drum
    shelf-a shelf-b shelf-c staging dock-1 dock-2 initial - position_type)
  (:init
    (rests DRUM-A shelf-a) (rests DRUM-B shelf-b) (rests DRUM-C shelf-c)
    (free staging) (free dock-1) (free dock-2))
  (:goal (and (delivered DRUM-B) (delivered DRUM-C))))
