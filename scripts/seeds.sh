#!/usr/bin/env bash
# Five training seeds of the plain PPO configuration fitted to the batched env at 256 plants
# (n_steps 64, batch 2048, 5 epochs, lr 1e-3), one after the other, each with the same step budget
# and a wall-clock cap (the shared 2-core machine gave a first pair of wall-budgeted runs 6.1 and 2.6
# CPU minutes in 11-12 minutes, so a wall budget alone made the seeds incomparable).
# Ran from an export of a commit (git archive HEAD | tar -x -C SNAP; run in SNAP, OUT absolute) so that
# edits to the working tree during the runs cannot change them; `python -m train` is `pma-gym train`.
#
# Usage: scripts/seeds.sh [STEPS] [MINUTES] [SEED ...]   (default: 1000000 steps, 9 min cap, seeds 0-4)
# OUT (default out/seeds/joint-ppo-n256) receives seedK/ per seed; scripts/rl_benchmark.sh copy
# puts them into results/. Ran twice: `scripts/seeds.sh 1000000 9` and
# `OUT=out/seeds/joint-ppo-n256-4M scripts/seeds.sh 4000000 8`.
set -euo pipefail
STEPS=${1:-1000000}
MIN=${2:-9}
shift 2 || true
SEEDS=${*:-0 1 2 3 4}
TRAIN=${TRAIN:-pma-gym train}
OUT=${OUT:-out/seeds/joint-ppo-n256}
# FLAGS: further train flags (e.g. --residual); HP: the --hp items, ';' between them (default: the
# batched-env PPO above);
# N: plants of the batched env. The residual seeds ran as
#   OUT=out/seeds/joint-ppo-residual N=64 FLAGS=--residual HP="eval_freq=250000;checkpoint_freq=125000" \
#     scripts/seeds.sh 1000000 12
# and the plain seeds on the absolute-error reward (the training reward |e| alone, rate weight 1e-4) as
#   OUT=out/seeds/joint-ppo-n256-8M-l1 HP="learning_rate=1.0e-3;n_steps=64;batch_size=2048;n_epochs=5;\
#     eval_freq=500000;checkpoint_freq=1000000;env_kwargs={error_weight: 0.0, effort_weight: 0.0, \
#     rate_weight: 1.0e-4, abs_error_weight: 1.0, termination_penalty: 1.0}" scripts/seeds.sh 8000000 22 0 2 4
#   (and, at the same time, the same with seeds 1 3); out/seeds/joint-ppo-n256-8M-l1rate the same with the
#   YAML's charges on the voltage and its change kept (effort_weight: 1.0e-3, rate_weight: 1.0e-2), seeds
#   1 3 and 2 4 side by side (its seed 0 is the pilot of that setting, the same command with a 20 min cap);
#   then the `l1` reward on training references whose sinusoid reaches 0.45 of the reference range (the
#   default reaches 0.15) and with the last 4 observations stacked, as
#   OUT=out/seeds/joint-ppo-n256-8M-l1sine-fs4 HP="learning_rate=1.0e-3;n_steps=64;batch_size=2048;\
#     n_epochs=5;eval_freq=500000;checkpoint_freq=1000000;env_kwargs={error_weight: 0.0, \
#     effort_weight: 0.0, rate_weight: 1.0e-4, abs_error_weight: 1.0, termination_penalty: 1.0};\
#     scenario={reference_range: [0.85, 1.3], ps: [202650.0, 506625.0], sine_amplitude: [0.0, 0.45]};\
#     frame_stack=4" scripts/seeds.sh 8000000 22 1 3   (and 2 4 beside it; seed 0 is its pilot)
#   and out/seeds/joint-ppo-n256-12M-l1sine-fs4 the same with ";eval_episodes=16" added,
#   `scripts/seeds.sh 12000000 30 0 2 4` beside `... 1 3`; out/seeds/joint-ppo-n256-12M-l1sine-fs4-lo the
#   same with `reference_range: [0.8, 1.3]`, stopped after seeds 0 and 1; out/seeds/joint-ppo-n256-12M-l1sine-fs4-ms6
#   the 12M set with up to 6 random parameter steps per training episode (`max_steps: 6` added to the
#   scenario mapping; the default is 3), `... 1` beside `... 2`, then `... 0` beside `... 3`, then `... 4`
FLAGS=${FLAGS:-}
N=${N:-256}
HP=${HP:-learning_rate=1.0e-3;n_steps=64;batch_size=2048;n_epochs=5;eval_freq=250000;checkpoint_freq=10000000}
IFS=';' read -ra HPS <<< "$HP"  # ';' between items, so that a YAML mapping may hold spaces
mkdir -p "$OUT"
for s in $SEEDS; do
  # shellcheck disable=SC2086  # FLAGS is a word list
  nice -n 10 $TRAIN --algo ppo --env pma_gym/PMAJoint-v0 --timesteps "$STEPS" --seed "$s" \
    --out "$OUT/seed$s" --max-minutes "$MIN" --vec-env batched --n-envs "$N" --no-progress $FLAGS \
    --hp "${HPS[@]}" > "$OUT/seed$s.log" 2>&1
done
