# Confirmation co-creation sessions: a third set of eight (new seeds, wordings and instrument
# states for the same eight styles), written on 2026-12-16 before any listener change was tried
# on the default and held-out sets, and used only to confirm a change chosen on those two
# (`copolicy cocreate --sessions check`). Same format as default.yaml.
name: check
seed: 6006
lead_in_s: 0.5
sessions:
  - {id: ck-sem-joyful, kind: semantic, instruction: "answer me with something bright and happy", intended_style: joyful,
     seed_notes: [E4, G4, C4, G4], seed_beats: [1, 1, 1, 1]}
  - {id: ck-sem-sad, kind: semantic, instruction: "a slow, sorrowful reply, please", intended_style: sad,
     seed_notes: [A4, G4, E4], seed_beats: [1, 1, 2], vibrating: [C4]}
  - {id: ck-sem-mysterious, kind: semantic, instruction: "something spooky and uncertain", intended_style: mysterious,
     seed_notes: [E4, B4, F4, D4], seed_beats: [1, 1, 1, 1]}
  - {id: ck-sem-playful, kind: semantic, instruction: "make a silly bouncing answer to this", intended_style: playful,
     seed_notes: [E4, E4, C4, G4], seed_beats: [0.5, 0.5, 1, 2], occluded: [A4]}
  - {id: ck-con-peaceful, kind: concerto, instruction: "gently keep me company, nothing loud", intended_style: peaceful,
     seed_notes: [C4, D4, E4, G4], seed_beats: [1, 1, 1, 1]}
  - {id: ck-con-solemn, kind: concerto, instruction: "accompany me like a slow ceremony", intended_style: solemn,
     seed_notes: [A4, D4, E4, C4], seed_beats: [1, 1, 1, 1], vibrating: [G4]}
  - {id: ck-con-energetic, kind: concerto, instruction: "drive it forward with me, quick and bright", intended_style: energetic,
     seed_notes: [C4, E4, G4, A4], seed_beats: [1, 1, 1, 1]}
  - {id: ck-con-dramatic, kind: concerto, instruction: "back me up with big, forceful hits", intended_style: dramatic,
     seed_notes: [B4, D4, F4, E4], seed_beats: [1, 1, 1, 1], occluded: [C4]}
