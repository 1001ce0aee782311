#!/usr/bin/env bash
# E-058 (prepared 2026-12-22, not yet run): `train.perception_batch` 8 alone at 128 px (B) against the
# default recipe (A: perception batch 16), GMP and BC-ResNet, seeds 0-2, on the 300-scene validation
# suite of E-056 — the lever E-056 left to measure on its own (E-055: 0.64-0.79x a training step).
# A is the default profile's own checkpoints (runs/train/{gmp,bc_resnet}/{0,1,2} of `make repro`), so
# only B trains here: ~2 h of one-core training (two runs side by side: ~1 h wall) and ~25 min of
# evaluation on the 2-core AVX2 EPYC. Resumable like E-056's script.
# Run from the repository root of a clone whose `make repro` has finished:
#   bash docs/experiments/e058/run.sh && .venv/bin/python docs/experiments/e056/analyse.py runs/e058/result.json runs/e058/eval
set -euo pipefail
suite=docs/experiments/e056/validation-300.yaml
mkdir -p runs/e058
sed 's/^  perception_batch: 16 /  perception_batch: 8  /' params.yaml > runs/e058/params-pb8.yaml
grep -q '^  perception_batch: 8 ' runs/e058/params-pb8.yaml || { echo "e058: params.yaml has no train.perception_batch: 16 line" >&2; exit 2; }
for policy in gmp bc_resnet; do for seed in 0 1 2; do
  test -f "runs/train/$policy/$seed/metrics.json" || { echo "e058: runs/train/$policy/$seed is not a finished default-profile run (make repro first)" >&2; exit 2; }
done; done
export PATH="$PWD/.venv/bin:$PATH" HF_HUB_OFFLINE=1 WANDB_MODE=disabled DVC_NO_ANALYTICS=1 MUJOCO_GL=egl \
  NUMBA_CACHE_DIR="$PWD/.cache/numba" HF_HOME="$PWD/.cache/hf"
stamp() { date -u +%Y-%m-%dT%H:%M:%SZ; }
train() {  # policy seed
  local policy=$1 seed=$2 out=runs/e058/train/B/$1/$2 start
  [ -f "$out/.e058-done" ] && return 0
  start=$(date +%s); echo "$(stamp) train B $policy $seed started"
  copolicy train --params runs/e058/params-pb8.yaml --policy "$policy" --seed "$seed" --dataset datasets/chime --perception datasets/perception --out "$out" --no-progress
  touch "$out/.e058-done"; echo "$(stamp) train B $policy $seed finished in $(( $(date +%s) - start )) s"
}
queue1() { train bc_resnet 0; train bc_resnet 1; }
queue2() { train bc_resnet 2; train gmp 0; train gmp 1; train gmp 2; }
queue1 > runs/e058/queue1.log 2>&1 & q1=$!
queue2 > runs/e058/queue2.log 2>&1 & q2=$!
wait $q1; wait $q2
for recipe in A B; do for policy in gmp bc_resnet; do for seed in 0 1 2; do
  checkpoint=runs/train/$policy/$seed; [ "$recipe" = B ] && checkpoint=runs/e058/train/B/$policy/$seed
  out=runs/e058/eval/$recipe/$policy/$seed
  [ -f "$out/.e058-done" ] && continue
  start=$(date +%s); echo "$(stamp) evaluate $recipe $policy $seed started"
  copolicy evaluate --params params.yaml --checkpoint "$checkpoint" --suite $suite --workers 2 --out "$out" --no-progress --force
  touch "$out/.e058-done"; echo "$(stamp) evaluate $recipe $policy $seed finished in $(( $(date +%s) - start )) s"
done; done; done
echo "$(stamp) E-058 done"
