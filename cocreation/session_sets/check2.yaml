# Second confirmation set: eight more sessions (new seeds, wordings and instrument states for the
# same eight styles), written on 2026-12-16 before the listener change chosen on default.yaml and
# heldout.yaml was run on them. With check.yaml it is the untouched confirmation (16 sessions):
# `copolicy cocreate --sessions check2`. Same format as default.yaml.
name: check2
seed: 7007
lead_in_s: 0.5
sessions:
  - {id: c2-sem-joyful, kind: semantic, instruction: "a happy little tune back at me", intended_style: joyful,
     seed_notes: [C4, E4, G4, E4], seed_beats: [0.5, 0.5, 1, 2], occluded: [B4]}
  - {id: c2-sem-sad, kind: semantic, instruction: "answer like a lonely evening", intended_style: sad,
     seed_notes: [E4, D4, A4], seed_beats: [2, 1, 1]}
  - {id: c2-sem-mysterious, kind: semantic, instruction: "reply with something secretive and strange", intended_style: mysterious,
     seed_notes: [B4, F4, E4, A4], seed_beats: [1, 1, 1, 1], vibrating: [D4]}
  - {id: c2-sem-playful, kind: semantic, instruction: "tease me back with a skipping answer", intended_style: playful,
     seed_notes: [G4, E4, G4, C4], seed_beats: [0.5, 0.5, 0.5, 0.5]}
  - {id: c2-con-peaceful, kind: concerto, instruction: "float along with me softly", intended_style: peaceful,
     seed_notes: [E4, G4, A4, G4], seed_beats: [1, 1, 1, 1], occluded: [F4]}
  - {id: c2-con-solemn, kind: concerto, instruction: "play with me slowly, like a hymn", intended_style: solemn,
     seed_notes: [D4, A4, F4, D4], seed_beats: [1, 1, 1, 1]}
  - {id: c2-con-energetic, kind: concerto, instruction: "keep up with me, lively and fast", intended_style: energetic,
     seed_notes: [G4, A4, C4, E4], seed_beats: [0.5, 0.5, 0.5, 0.5], vibrating: [B4]}
  - {id: c2-con-dramatic, kind: concerto, instruction: "hit back hard and bold with me", intended_style: dramatic,
     seed_notes: [A4, E4, F4, B4], seed_beats: [1, 1, 1, 1]}
