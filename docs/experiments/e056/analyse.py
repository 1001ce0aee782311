"""E-056 (and E-058, E-063): per-seed Acc_a of each (recipe, policy) on a suite and the paired difference of every other recipe - A per policy.

Run from the repository root after run.sh: `.venv/bin/python docs/experiments/e056/analyse.py [out.json [EVAL_ROOT]]`
(EVAL_ROOT: runs/e056/eval, holding <recipe>/<policy>/<seed>/trials/*.json, trial rows of the
current `evaluation.trial_row.TrialRow`; E-056's own files, written at 7e071f4, predate it)."""

import dataclasses
import json
import sys
from pathlib import Path

from evaluation.seed_stats import method_summary, paired_difference, seed_scene
from evaluation.trial_row import TrialRow

root = Path(sys.argv[2] if len(sys.argv) > 2 else "runs/e056/eval")
rows = {}
for path in sorted(root.glob("*/*/*/trials/*.json")):
    recipe, policy, seed = path.parts[-5], path.parts[-4], int(path.parts[-3])
    trial = TrialRow.from_dict(json.loads(path.read_text()), str(path))
    if trial.training_seed != seed:
        raise ValueError(f"{path}: a trial of training seed {trial.training_seed} in the folder of seed {seed}")
    rows.setdefault((recipe, policy), []).append(trial)
out = {}
for (recipe, policy), r in sorted(rows.items()):
    data = seed_scene(r)
    per_seed = {str(s): round(float(data.acc_a[i].mean()), 4) for i, s in enumerate(data.seeds)}
    summary = method_summary(data)
    out[f"{recipe}/{policy}"] = {"n_scenes": len(data.scenes), "per_seed_acc_a": per_seed, "acc_a": summary["acc_a"], "acc": summary["acc"]}
    print(recipe, policy, "n", len(data.scenes), "per seed Acc_a", per_seed, "Acc_a", summary["acc_a"])
for recipe, policy in sorted(k for k in rows if k[0] != "A" and ("A", k[1]) in rows):  # every recipe against A, paired
    for metric in ("acc_a", "acc"):
        pick = (lambda r: dataclasses.replace(r, acc_t=1.0)) if metric == "acc_a" else (lambda r: r)  # Acc_a alone: Acc_t held at 1
        b, a = ([pick(r) for r in rows[(x, policy)]] for x in (recipe, "A"))
        d = paired_difference(seed_scene(b), seed_scene(a))
        out[f"{recipe}-A/{policy}/{metric}"] = d
        print(
            f"{recipe} - A",
            policy,
            metric,
            {k: d[k] for k in ("mean", "ci95", "n_scenes", "seeds_a", "seeds_b")},
            "resolves at",
            d["resolves_at"],
        )
Path(sys.argv[1] if len(sys.argv) > 1 else "runs/e056/result.json").write_text(json.dumps(out, indent=1, default=float))
