# Substitute for the paper's ManiSkill2 sanity check: shifts the policies never saw in training.
name: generalisation
description: other rack layout, lighting, camera pose and visual distractors
seed: 3003
groups:
  - name: pentatonic-rack          # 5 tubes C D E G A: other tube lengths, spacing and note slots
    trials: 20
    notes: [C4, D4, E4, G4, A4]
  - name: dim-light                # light intensity x0.45 (training: 0.5-0.9)
    trials: 20
    light_scale: 0.45
  - name: camera-shift             # camera moved 3 cm and re-aimed 4 cm (training jitter: 0.8 / 1.5 cm)
    trials: 20
    camera_shift_m: [0.0, 0.03, 0.0]
    camera_lookat_shift_m: [0.0, 0.0, -0.04]
  - name: distractors              # 4 coloured objects behind and beside the rack (visual only)
    trials: 20
    distractors: 4
