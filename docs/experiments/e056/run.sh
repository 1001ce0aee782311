#!/usr/bin/env bash
# E-056: 128 px / perception batch 16 (A, the default recipe) against 96 px / perception batch 8 (B),
# GMP and BC-ResNet, seeds 0-1, two one-thread trainings at a time; then every checkpoint on the
# 300-scene validation suite. Resumable: a finished training is skipped, an unfinished one resumes itself.
# Run from the repository root after `make setup` and the data stages (`python -m copolicy.repro build perception`):
#   bash docs/experiments/e056/run.sh
set -euo pipefail
here=docs/experiments/e056
mkdir -p runs/e056
# recipe B's params: params.yaml with train.perception_batch 8 (the one line that differs)
sed 's/^  perception_batch: 16 /  perception_batch: 8  /' params.yaml > runs/e056/params-pb8.yaml
grep -q '^  perception_batch: 8 ' runs/e056/params-pb8.yaml || { echo "e056: params.yaml has no train.perception_batch: 16 line" >&2; exit 2; }
export PATH="$PWD/.venv/bin:$PATH" HF_HUB_OFFLINE=1 WANDB_MODE=disabled DVC_NO_ANALYTICS=1 MUJOCO_GL=egl \
  NUMBA_CACHE_DIR="$PWD/.cache/numba" HF_HOME="$PWD/.cache/hf"
stamp() { date -u +%Y-%m-%dT%H:%M:%SZ; }
train() {  # policy seed recipe
  local policy=$1 seed=$2 recipe=$3 out=runs/e056/train/$3/$1/$2 start
  [ -f "$out/.e056-done" ] && return 0
  start=$(date +%s); echo "$(stamp) train $recipe $policy $seed started"
  if [ "$recipe" = A ]; then
    copolicy train --params params.yaml --policy "$policy" --seed "$seed" --dataset datasets/chime --perception datasets/perception --out "$out" --no-progress
  else
    copolicy train --params runs/e056/params-pb8.yaml --policy "$policy" --seed "$seed" --set image_size=96 --dataset datasets/chime --perception datasets/perception --out "$out" --no-progress
  fi
  touch "$out/.e056-done"; echo "$(stamp) train $recipe $policy $seed finished in $(( $(date +%s) - start )) s"
}
queue1() { train bc_resnet 0 A; train bc_resnet 1 A; }
queue2() { train bc_resnet 0 B; train bc_resnet 1 B; train gmp 0 A; train gmp 1 A; train gmp 0 B; train gmp 1 B; }
queue1 > runs/e056/queue1.log 2>&1 & q1=$!
queue2 > runs/e056/queue2.log 2>&1 & q2=$!
wait $q1; wait $q2
for recipe in A B; do for policy in gmp bc_resnet; do for seed in 0 1; do
  out=runs/e056/eval/$recipe/$policy/$seed
  start=$(date +%s); echo "$(stamp) evaluate $recipe $policy $seed started"
  copolicy evaluate --params params.yaml --checkpoint runs/e056/train/$recipe/$policy/$seed --suite $here/validation-300.yaml --workers 2 --out "$out" --no-progress --force
  echo "$(stamp) evaluate $recipe $policy $seed finished in $(( $(date +%s) - start )) s"
done; done; done
echo "$(stamp) E-056 done"
