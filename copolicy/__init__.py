"""The composition root: the `copolicy` command line and the params loader above the three
packages `pipeline` (world, teleoperation, recording, datasets, anchors, music, ratings),
`training` (policies, trainer) and `evaluation` (rollouts, metrics, studies, reports)."""
