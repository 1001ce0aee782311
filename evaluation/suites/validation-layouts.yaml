# Selection data for layout randomisation (E-050): scenes drawn like the training scenes
# *including their rack layout* (world.layouts: tube count, pitch run, spacing), from a seed of
# their own. Not an evaluation suite; the held-out layout families are in `generalisation`.
name: validation-layouts
description: 60 scenes with rack layouts drawn like collection's, for model selection (not an evaluation suite)
seed: 5005
groups:
  - {name: drawn-layouts, trials: 60, layouts: true}
