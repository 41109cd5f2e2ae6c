#!/usr/bin/env bash
# The benchmark behind docs/benchmark/, exactly as run (after OUT=results scripts/train_all.sh).
# It regenerates the committed docs/benchmark/ (an explicit --out); a first look: pma-gym benchmark --quick.
set -euo pipefail
cd "$(dirname "$0")/.."
pma-gym benchmark \
  --agent results/rl-benchmark/joint-ppo results/rl-benchmark/joint-ppo-lr1e-3 results/rl-benchmark/joint-sac results/rl-benchmark/joint-sac-residual \
          results/rl-benchmark/joint-sac-residual-seed1 results/rl-benchmark/joint-ppo-residual \
  --seeds 0 1 2 --out docs/benchmark --plot-scenario thesis-7 mismatch-mass-heavy --jobs 2
python scripts/training_table.py results/rl-benchmark > docs/benchmark/training.md
python scripts/eval_set_baselines.py > docs/benchmark/eval_set_baselines.txt
