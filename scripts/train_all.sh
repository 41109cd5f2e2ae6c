#!/usr/bin/env bash
# The trainings behind results/ and docs/benchmark/, exactly as run.
#
# They ran on a shared 2-core development machine, at most two at a time, each with a 24-minute
# wall-clock budget (--max-minutes 24; the step budget --timesteps was never reached), one torch
# thread each. To keep them immune to uncommitted edits in the working tree they ran from an
# export of a commit (git archive | tar -x -C SNAPSHOT) with PYTHONPATH pointing there;
# `python -m train ARGS` is `pma-gym train ARGS`. The revision is in each config.yml.
# `--vec-env dummy` was the default then (now `auto`, the batched env for plain agents).
#
# Usage: scripts/train_all.sh [pair]   pair = 1 | 2 | 3 (default: all, pairs in sequence)
# Writes into out/results (ignored by git); OUT=results/rl-benchmark regenerates the committed folders.
# TRAIN='python -m train' is what ran; TRAIN defaults to the equivalent `pma-gym train`.
set -euo pipefail
cd "$(dirname "$0")/.."
TRAIN=${TRAIN:-pma-gym train}
OUT=${OUT:-out/results}
mkdir -p "$OUT/logs"

pair1() {  # started 12:01-12:03 UTC
  $TRAIN --algo ppo --env pma_gym/PMAJoint-v0 --timesteps 3000000 --seed 0 --out "$OUT/joint-ppo" \
    --max-minutes 24 --vec-env dummy --hp eval_freq=50000 > "$OUT/logs/joint-ppo.log" 2>&1 &
  $TRAIN --algo sac --env pma_gym/PMAJoint-v0 --residual --timesteps 500000 --seed 0 \
    --out "$OUT/joint-sac-residual" --max-minutes 24 > "$OUT/logs/joint-sac-residual.log" 2>&1 &
  wait
}

pair2() {  # started 12:25-12:27 UTC. SAC with fewer, smaller updates: the shared CPUs gave each run
           # about a quarter of a core, and the pure SAC of pair 1's settings would get ~25k steps
  $TRAIN --algo sac --env pma_gym/PMAJoint-v0 --timesteps 500000 --seed 0 --out "$OUT/joint-sac" \
    --max-minutes 24 --vec-env dummy --hp train_freq=4 gradient_steps=1 batch_size=128 "policy_kwargs={net_arch: [64, 64]}" \
    > "$OUT/logs/joint-sac.log" 2>&1 &
  $TRAIN --algo ppo --env pma_gym/PMAJoint-v0 --residual --timesteps 3000000 --seed 0 \
    --out "$OUT/joint-ppo-residual" --max-minutes 24 > "$OUT/logs/joint-ppo-residual.log" 2>&1 &
  wait
}

pair3() {  # started 12:50-12:52 UTC: PPO with a larger learning rate on the batched vector
           # env (16 plants), 22 minutes, and a second training seed of the residual SAC. That one
           # diverged to NaN after 10k steps (a NaN nominal voltage at a non-finite terminal state,
           # fixed in train/wrappers.py) and was restarted at 13:04 UTC with 20 minutes.
  $TRAIN --algo sac --env pma_gym/PMAJoint-v0 --residual --timesteps 500000 --seed 1 \
    --out "$OUT/joint-sac-residual-seed1" --max-minutes 20 --hp eval_freq=5000 > "$OUT/logs/joint-sac-residual-seed1.log" 2>&1 &
  $TRAIN --algo ppo --env pma_gym/PMAJoint-v0 --timesteps 3000000 --seed 0 --out "$OUT/joint-ppo-lr1e-3" \
    --max-minutes 22 --vec-env batched --hp learning_rate=1.0e-3 n_envs=16 n_steps=256 \
    > "$OUT/logs/joint-ppo-lr1e-3.log" 2>&1 &
  wait
}

case "${1:-all}" in
  1) pair1 ;;
  2) pair2 ;;
  3) pair3 ;;
  all) pair1; pair2; pair3 ;;
  *) echo "usage: $0 [1|2|3|all]" >&2; exit 2 ;;
esac
