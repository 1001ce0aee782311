#!/usr/bin/env bash
# E-063 (prepared 2026-12-22, not yet run; run end to end on the smoke profile): the layouts recipe (world.layouts.enabled: true, E-050),
# one change at a time, GMP seeds 0-1, selected on `validation` (fixed rack, 60 scenes) and
# `validation-layouts` (60 drawn layouts) only — never on an evaluation suite (issue #36):
#   A  the layouts recipe of E-050 (the default profile with layouts drawn);
#   B  A + the planned-tube read-out (`--set aux_target_weight=10`, the rack-pose read-out's weight);
#   C  A + a brightness gain per training frame (train.image_brightness [0.4, 1.1]: the dim-light shift);
#   D  A's wall time spent on steps: 96 px frames (E-055: ~0.5x a GMP step) for 2,000 steps
#      (E-050: the precision lost is the kind steps buy);
#   E  twice the demonstrations per layout family (2,000, A's recipe otherwise; its own data).
# The layouts data (1,000 demonstrations, 12,000 perception scenes) is collected into runs/e063/data
# from a params file that differs from params.yaml in that one line; E's 2,000 into runs/e063/data-2000.
# Cost on the 2-core AVX2 EPYC of 2026-12-22 (GMP ~1.5 s a step side by side): data ~1 h 40 min,
# training ~3 h of two one-thread runs side by side, evaluation ~30 min. Resumable: a finished step
# is skipped.
# Run from the repository root of a clone after `make setup`, with nothing else on the cores:
#   bash docs/experiments/e063/run.sh && for s in validation validation-layouts; do
#     .venv/bin/python docs/experiments/e056/analyse.py runs/e063/result-$s.json runs/e063/eval-$s; done
set -euo pipefail
out=runs/e063
data=$out/data
mkdir -p "$data"
sed 's/^    enabled: false                        # false: every scene has world.rack above$/    enabled: true/' params.yaml > $out/params-A.yaml
grep -q '^    enabled: true$' $out/params-A.yaml || { echo "e063: params.yaml has no world.layouts.enabled: false line" >&2; exit 2; }
sed 's/^  image_brightness: \[1.0, 1.0\] /  image_brightness: [0.4, 1.1] /' $out/params-A.yaml > $out/params-C.yaml
grep -q '^  image_brightness: \[0.4, 1.1\]' $out/params-C.yaml || { echo "e063: params.yaml has no train.image_brightness: [1.0, 1.0] line" >&2; exit 2; }
sed 's/^    collect: {episodes: 1000}$/    collect: {episodes: 2000}/' $out/params-A.yaml > $out/params-E.yaml
grep -q '^    collect: {episodes: 2000}$' $out/params-E.yaml || { echo "e063: params.yaml has no profiles.default.collect: {episodes: 1000} line" >&2; exit 2; }
export PATH="$PWD/.venv/bin:$PATH" HF_HUB_OFFLINE=1 WANDB_MODE=disabled DVC_NO_ANALYTICS=1 MUJOCO_GL=egl \
  NUMBA_CACHE_DIR="$PWD/.cache/numba" HF_HOME="$PWD/.cache/hf"
stamp() { date -u +%Y-%m-%dT%H:%M:%SZ; }
once() {  # marker command...: run the command unless its marker exists, timed
  local marker=$1 start; shift
  [ -f "$marker" ] && return 0
  start=$(date +%s); echo "$(stamp) $* started"
  "$@"
  mkdir -p "$(dirname "$marker")"; touch "$marker"; echo "$(stamp) finished in $(( $(date +%s) - start )) s: $*"
}
collect_data() {  # params-file data-folder
  local params=$1 dir=$2
  for shard in 0 1; do
    once $dir/.collect-$shard copolicy collect --params $params --shard $shard --out $dir/raw/shard-$shard --no-progress
  done
  once $dir/.build copolicy build --params $params --raw $dir/raw --out $dir/chime
}
collect_data $out/params-A.yaml $data
collect_data $out/params-E.yaml $out/data-2000
once $data/.perception copolicy perception --params $out/params-A.yaml --out $data/perception --no-progress
train() {  # variant seed
  local variant=$1 seed=$2 params=$out/params-A.yaml dataset=$data/chime extra=()
  case $variant in
    B) extra=(--set aux_target_weight=10) ;;
    C) params=$out/params-C.yaml ;;
    D) extra=(--set image_size=96 --steps 2000) ;;
    E) dataset=$out/data-2000/chime ;;
  esac
  once $out/train/$variant/gmp/$seed/.e063-done copolicy train --params $params --policy gmp --seed $seed "${extra[@]}" \
    --dataset $dataset --perception $data/perception --out $out/train/$variant/gmp/$seed --no-progress
}
queue1() { train A 0; train B 0; train C 0; train D 0; train E 0; }
queue2() { train A 1; train B 1; train C 1; train D 1; train E 1; }
queue1 > $out/queue1.log 2>&1 & q1=$!
queue2 > $out/queue2.log 2>&1 & q2=$!
wait $q1; wait $q2
for suite in validation validation-layouts; do for variant in A B C D E; do for seed in 0 1; do
  once $out/eval-$suite/$variant/gmp/$seed/.e063-done copolicy evaluate --params $out/params-A.yaml --checkpoint $out/train/$variant/gmp/$seed \
    --suite evaluation/suites/$suite.yaml --workers 2 --out $out/eval-$suite/$variant/gmp/$seed --no-progress --force
done; done; done
echo "$(stamp) E-063 done"
