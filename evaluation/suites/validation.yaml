# Selection and diagnostics (the learnability ladder, training choices): scenes drawn like the
# training and default-suite scenes from a seed of their own, so nothing is tuned on an
# evaluation suite's trials. Trial i uses SeedSequence([seed, i]).
name: validation
description: 60 scenes from the training distribution for model selection and the ladder (not an evaluation suite)
seed: 4004
groups:
  - {name: in-distribution, trials: 60}
