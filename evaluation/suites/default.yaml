# The paper's chime-striking evaluation: 100 randomised scenes drawn exactly like the training
# scenes (rack pose, lighting, camera jitter, occluded and vibrating tubes, detuning), from a
# seed disjoint from collection (collect.seed = 0). Trial i uses SeedSequence([seed, i]).
name: default
description: 100 scenes from the training distribution, held-out seeds
seed: 1001
groups:
  - {name: in-distribution, trials: 100}
