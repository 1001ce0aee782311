#!/usr/bin/env bash
# E-065 (prepared 2026-12-22, not yet run; run end to end on the smoke profile): the expert-consistency check for every policy under the
# hearing of E-061 (issue #37), on the untouched `check` sessions (calibration study: heldout, 10
# raters, panel seed 0), with the default profile's checkpoints: seed 0 of every policy the default
# trains, seeds 1 and 2 of the two it trains three times (GMP, BC-ResNet). One `copolicy cocreate`
# a seed; each prints policy - expert on plans both performed cleanly, mean [95 % CI] (pairs), and
# whether the listeners' validity checks pass. Resumable: a finished seed is skipped.
# Usage, from the repository root of a clone whose `make repro` has finished:
#   bash docs/experiments/e065/consistency.sh [RUN_ROOT]   (default: .; reads RUN_ROOT/runs/train, RUN_ROOT/datasets/anchors)
set -euo pipefail
run=${1:-.}
out=runs/e065
export PATH="$PWD/.venv/bin:$PATH" HF_HUB_OFFLINE=1 WANDB_MODE=disabled DVC_NO_ANALYTICS=1 MUJOCO_GL=egl NUMBA_CACHE_DIR="$PWD/.cache/numba"
mkdir -p $out
policies() {  # seed -> the policies with a finished checkpoint of that seed, and the expert
  local seed=$1 names=()
  for p in gmp bc_resnet diffusion act bc_tokens gp2e; do
    [ -f "$run/runs/train/$p/$seed/model/model.safetensors" ] && names+=("$p")
  done
  [ ${#names[@]} -gt 0 ] || { echo "e065: no checkpoint of seed $seed under $run/runs/train" >&2; exit 2; }
  echo "${names[*]} expert"
}
for seed in 0 1 2; do
  [ -f $out/seed-$seed/summary.json ] && continue
  params=$out/params-seed$seed.yaml
  .venv/bin/python - "$run/runs/train" "$seed" "$params" $(policies $seed) <<'PY'
import sys, yaml
checkpoints, seed, out, *names = sys.argv[1], int(sys.argv[2]), sys.argv[3], *sys.argv[4:]
p = yaml.safe_load(open("params.yaml"))
p["cocreate"].update({"sessions": "check", "policies": names, "checkpoints_dir": checkpoints,
                      "checkpoint_seed": seed, "validity_sessions": ["heldout"]})
yaml.safe_dump(p, open(out, "w"), sort_keys=False)
PY
  copolicy cocreate --params "$params" --bank "$run/datasets/anchors" --out $out/seed-$seed --no-progress
done
for seed in 0 1 2; do
  .venv/bin/python -c "import json,sys; s=json.load(open(sys.argv[1])); rows=[(c['policy'], round(c['mean'],1), [round(x,1) for x in c['ci95']], c['n_pairs'], c['passed']) for c in s['consistency']]; print(sys.argv[2], rows or 'no plan performed cleanly by a policy and the expert', 'validity', s['validity']['passed'])" "$out/seed-$seed/summary.json" "seed $seed"
done
