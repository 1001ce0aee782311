# The paper's ablation protocol: 30 randomly positioned chimes. The rack pose range is the
# training range; occlusion and vibration are off so the ablation measures localisation and
# striking of the GMP components, not the constraint handling.
name: ablation
description: 30 randomly positioned racks, no occlusion or vibration
seed: 2002
groups:
  - name: random-position
    trials: 30
    randomization: {p_occluded: 0.0, p_vibrating: 0.0}
