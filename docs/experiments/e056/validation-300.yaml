# Selection data for recipe levers (E-056): the validation suite's scenes (seed 4004, trial i =
# SeedSequence([4004, i]); the first 60 are `validation`'s), 300 of them, so that a lever's
# difference is measured off the 60-scene suite's ceiling. Not an evaluation suite.
name: validation-300
description: 300 scenes from the training distribution for selecting a recipe lever (not an evaluation suite)
seed: 4004
groups:
  - {name: in-distribution, trials: 300}
