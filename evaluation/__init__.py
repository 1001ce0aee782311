"""Closed-loop striking evaluation, the co-creation study and the reports.

`scenarios` (suite files -> seeded trials), `controllers` (a trained policy or the scripted
expert behind one interface), `rollout` (one trial in the simulator: frame -> policy call ->
execution -> contacts -> audio -> transcription), `errors` (E_sem / E_vis / E_exec labels),
`metrics` (Acc_a, Acc_t, Acc with bootstrap CIs, Freq), `evaluate` (a suite for one checkpoint,
resumable, parallel), `cocreate` (planner x policy sessions and the rating panel), `reporting`
(tables, figures, report.md / report.html).
"""
