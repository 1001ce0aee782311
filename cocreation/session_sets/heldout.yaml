# Held-out co-creation sessions: new seeds, wordings and instrument states for the same eight
# styles, written after the listeners' weights and answer gate were chosen on `default.yaml`.
# Use them to check the listener validity controls on sessions the panel was not tuned on
# (`copolicy cocreate --sessions heldout`, or params `cocreate.sessions: heldout`). Same format
# as default.yaml.
name: heldout
seed: 5005
lead_in_s: 0.5
sessions:
  - {id: ho-sem-joyful, kind: semantic, instruction: "give me a cheerful sunny answer", intended_style: joyful,
     seed_notes: [D4, F4, A4, G4], seed_beats: [1, 1, 1, 1], vibrating: [B4]}
  - {id: ho-sem-sad, kind: semantic, instruction: "reply with something melancholy and quiet", intended_style: sad,
     seed_notes: [E4, D4, C4], seed_beats: [1, 1, 2]}
  - {id: ho-sem-mysterious, kind: semantic, instruction: "an eerie, strange little answer please", intended_style: mysterious,
     seed_notes: [B4, F4, G4, E4], seed_beats: [1, 1, 1, 1], occluded: [C4]}
  - {id: ho-sem-playful, kind: semantic, instruction: "tease my tune, make it skip and jump", intended_style: playful,
     seed_notes: [C4, C4, G4, E4], seed_beats: [0.5, 0.5, 1, 2]}
  - {id: ho-con-peaceful, kind: concerto, instruction: "play softly under my line, keep it calm", intended_style: peaceful,
     seed_notes: [G4, F4, E4, D4], seed_beats: [1, 1, 1, 1], occluded: [B4]}
  - {id: ho-con-solemn, kind: concerto, instruction: "a grave and dignified accompaniment", intended_style: solemn,
     seed_notes: [D4, A4, G4, F4], seed_beats: [1, 1, 1, 1]}
  - {id: ho-con-energetic, kind: concerto, instruction: "push me on, fast and lively", intended_style: energetic,
     seed_notes: [E4, G4, A4, B4], seed_beats: [1, 1, 1, 1], vibrating: [D4]}
  - {id: ho-con-dramatic, kind: concerto, instruction: "accompany me with bold, intense strikes", intended_style: dramatic,
     seed_notes: [F4, C4, D4, A4], seed_beats: [1, 1, 1, 1]}
