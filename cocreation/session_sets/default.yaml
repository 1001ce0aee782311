# Co-creation sessions (copolicy cocreate). semantic: a spoken/text intent and a seed motif; the
# robot answers from the next bar. concerto: a human line to accompany; the human keeps playing
# the line while the robot responds. `intended_style` is what the human meant; planners never
# see it (they read the instruction), listeners are told it as the session's brief.
# occluded / vibrating: the instrument state (note names) during the session.
name: default
seed: 4004
lead_in_s: 0.5
sessions:
  - {id: sem-joyful, kind: semantic, instruction: "play something happy and bright back to me", intended_style: joyful,
     seed_notes: [C4, E4, G4, E4], seed_beats: [1, 1, 1, 1]}
  - {id: sem-sad, kind: semantic, instruction: "answer with a sad, slow and tender phrase", intended_style: sad,
     seed_notes: [A4, G4, E4, D4], seed_beats: [1, 1, 1, 1], occluded: [B4]}
  - {id: sem-mysterious, kind: semantic, instruction: "make it sound mysterious, like a secret in the dark", intended_style: mysterious,
     seed_notes: [D4, F4, E4], seed_beats: [1, 1, 2], vibrating: [C4]}
  - {id: sem-playful, kind: semantic, instruction: "something playful and bouncy, have fun with my tune", intended_style: playful,
     seed_notes: [G4, E4, G4, A4], seed_beats: [0.5, 0.5, 1, 2]}
  - {id: con-peaceful, kind: concerto, instruction: "accompany my melody gently and calmly", intended_style: peaceful,
     seed_notes: [E4, D4, C4, D4], seed_beats: [1, 1, 1, 1]}
  - {id: con-solemn, kind: concerto, instruction: "support me with a solemn, stately accompaniment", intended_style: solemn,
     seed_notes: [C4, G4, F4, E4], seed_beats: [1, 1, 1, 1], occluded: [A4]}
  - {id: con-energetic, kind: concerto, instruction: "play along with energy, drive it forward", intended_style: energetic,
     seed_notes: [G4, A4, B4, G4], seed_beats: [1, 1, 1, 1]}
  - {id: con-dramatic, kind: concerto, instruction: "back me up with something dramatic and bold", intended_style: dramatic,
     seed_notes: [A4, E4, F4, D4], seed_beats: [1, 1, 1, 1], vibrating: [G4]}
