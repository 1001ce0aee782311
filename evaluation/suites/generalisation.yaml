# Substitute for the paper's ManiSkill2 sanity check: shifts the policies never saw in training.
name: generalisation
description: held-out rack layouts, lighting, camera pose and visual distractors
seed: 3003
groups:
  - name: pentatonic-rack          # held-out layout: 5 tubes C D E G A at 6.5 cm (a count and a gapped pitch set world.layouts never draws)
    trials: 20
    notes: [C4, D4, E4, G4, A4]
    spacing_m: 0.065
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
  - name: wide-rack                # (last, so the groups above keep their trial seeds) held-out layout: 6 tubes C4-A4 at 8.5 cm (spacing beyond world.layouts' 5.5-7.5 cm)
    trials: 20
    notes: [C4, D4, E4, F4, G4, A4]
    spacing_m: 0.085
