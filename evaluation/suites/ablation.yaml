# The paper's ablation protocol (30 randomly positioned chimes), three times over: 90 scenes, so
# each single-seed variant's paired ΔAcc has n = 90 (issue #11; trials 0-29 are the earlier
# 30-scene suite's). The rack pose range is the training range; occlusion and vibration are off
# so the ablation measures localisation and striking of the GMP components, not the constraint
# handling.
name: ablation
description: 90 randomly positioned racks, no occlusion or vibration
seed: 2002
groups:
  - name: random-position
    trials: 90
    randomization: {p_occluded: 0.0, p_vibrating: 0.0}
