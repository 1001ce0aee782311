"""Closed-loop striking evaluation and the reports.

`scenarios` (suite files -> seeded trials), `controllers` (a trained policy or the scripted
expert behind one interface), `rollout` (one trial in the simulator: frame -> policy call ->
execution -> contacts -> audio -> transcription), `errors` (E_sem / E_vis / E_exec labels),
`metrics` (Acc_a, Acc_t, Acc with bootstrap CIs, Freq), `evaluate` (a suite for one checkpoint,
resumable, parallel), `reporting` (tables, figures, report.md / report.html; the co-creation
sections from the `cocreate` stage's files, not its code).
"""
