#!/usr/bin/env bash
# E-060, step 3: the expert-consistency check under the panel of E-060, on the untouched `check`
# sessions (calibration study: heldout), GMP and BC-ResNet against the scripted expert, with the
# default profile's checkpoints of one training seed each run.
# Usage, from the repository root: bash docs/experiments/e060/consistency.sh CHECKPOINTS_DIR BANK SEED...
#   (E-060: CHECKPOINTS_DIR=/work/run-743a866/runs/train, BANK=/work/run-743a866/datasets/anchors, the
#   default run of 743a866; seeds 0 and 1)
set -euo pipefail
checkpoints=$1 bank=$2; shift 2
export PATH="$PWD/.venv/bin:$PATH" HF_HUB_OFFLINE=1 WANDB_MODE=disabled DVC_NO_ANALYTICS=1 MUJOCO_GL=egl NUMBA_CACHE_DIR="$PWD/.cache/numba"
mkdir -p runs/e060/consistency
for seed in "$@"; do
  params=runs/e060/consistency/params-seed$seed.yaml
  .venv/bin/python - "$checkpoints" "$seed" "$params" <<'PY'
import sys, yaml
checkpoints, seed, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
p = yaml.safe_load(open("params.yaml"))
p["cocreate"].update({"sessions": "check", "policies": ["gmp", "bc_resnet", "expert"], "checkpoints_dir": checkpoints,
                      "checkpoint_seed": seed, "validity_sessions": ["heldout"]})
yaml.safe_dump(p, open(out, "w"), sort_keys=False)
PY
  copolicy cocreate --params "$params" --bank "$bank" --out "runs/e060/consistency/seed-$seed" --no-progress
  .venv/bin/python -c "import json,sys; s=json.load(open(sys.argv[1])); print(sys.argv[2], [(c['policy'], round(c['mean'],1), [round(x,1) for x in c['ci95']], c['n_pairs'], c['passed']) for c in s['consistency']], 'validity', s['validity']['passed'])" "runs/e060/consistency/seed-$seed/summary.json" "seed $seed"
done
