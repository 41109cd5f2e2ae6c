#!/usr/bin/env bash
# After scripts/seeds.sh: tune the baselines on Ray Tune, then benchmark the five seeds against every
# baseline (1 ms, held at 10 ms, tuned) with the seed statistics; writes docs/benchmark/seeds/ and
# results/sweeps/. Exactly as run; `pma-gym` is `python -m pma_gym` from the same checkout.
#
# Usage: scripts/rl_benchmark.sh [sweeps|copy|benchmark]   (default: all three, in order)
set -euo pipefail
cd "$(dirname "$0")/.."
PMA=${PMA:-pma-gym}
# the seed sets of scripts/seeds.sh: OUT folder -> results/STUDY/NAME-seedK
SETS=${SETS:-"out/seeds/joint-ppo-n256:plain-seeds/joint-ppo-n256 out/seeds/joint-ppo-n256-4M:plain-seeds/joint-ppo-n256-4M
  out/seeds/joint-ppo-residual:residual-seeds/joint-ppo-residual-cw out/seeds/joint-ppo-residual-early:residual-seeds/joint-ppo-residual-cw-16k
  out/seeds/joint-ppo-residual-basis-tv:residual-agent/joint-ppo-residual-basis out/seeds/joint-ppo-n256-8M-l1:plain-seeds/joint-ppo-n256-8M-l1
  out/seeds/joint-ppo-n256-8M-l1rate:plain-seeds/joint-ppo-n256-8M-l1rate
  out/seeds/joint-ppo-n256-8M-l1sine-fs4:plain-seeds/joint-ppo-n256-8M-l1sine-fs4
  out/seeds/joint-ppo-n256-12M-l1sine-fs4:plain-seeds/joint-ppo-n256-12M-l1sine-fs4
  out/seeds/joint-ppo-n256-12M-l1sine-fs4-ms6:plain-agent/joint-ppo-n256-12M-l1sine-fs4-ms6"}
# sets whose final models are benchmarked too, as results/final-model-records/NAME-final-seedK (the best
# model by the evaluation reward need not be the one that meets the targets). The committed records keep
# the benchmark rows, config, evaluations and statistics of those final models, not model.zip itself
FINAL_SETS=${FINAL_SETS:-"out/seeds/joint-ppo-residual-basis-tv:final-model-records/joint-ppo-residual-basis
  out/seeds/joint-ppo-n256-8M-l1:final-model-records/joint-ppo-n256-8M-l1 out/seeds/joint-ppo-n256-8M-l1rate:final-model-records/joint-ppo-n256-8M-l1rate
  out/seeds/joint-ppo-n256-12M-l1sine-fs4:final-model-records/joint-ppo-n256-12M-l1sine-fs4
  out/seeds/joint-ppo-n256-12M-l1sine-fs4-ms6:final-model-records/joint-ppo-n256-12M-l1sine-fs4-ms6"}

sweeps() {  # 12 Optuna trials each on 4 of the agents' evaluation episodes (the 10 ms pair first, the
            # 1 ms three in a later session)
  for spec in "flatness-nominal 10ms" "pid 10ms" "flatness-nominal 1ms" "pid 1ms" "flatness-oracle 1ms"; do
    set -- $spec
    name="$1-$2-tuned"
    period=(); [ "$2" = 10ms ] && period=(--control-period 0.01)
    nice -n 10 $PMA sweep --kind baseline --name "$name" --baseline "$1" "${period[@]}" --trials 12 \
      --episodes 4 --out "out/sweeps/$name" --verbose 0
    mkdir -p "results/sweeps/$name"
    cp -r "out/sweeps/$name/trials.csv" "out/sweeps/$name/best.yml" "out/sweeps/$name/curves" \
      "results/sweeps/$name/"
  done
}

copy_sets() {  # SETS SUFFIX MODEL STATS: each seed's MODEL and STATS -> results/STUDY/NAME${SUFFIX}-seedK/
  shopt -s nullglob  # a set whose folder is not here is skipped
  for set in $1; do
    for d in "${set%%:*}"/seed*/; do
      local dest="results/${set##*:}$2-$(basename "$d")"
      mkdir -p "$dest"
      cp "$d/$3" "$d/$4" "$d"/config.yml "$d"/evaluations.npz "$dest/"
    done
  done
}

copy() {  # the trained seeds' best models (and of FINAL_SETS the final ones), without checkpoints
  copy_sets "$SETS" "" best_model.zip vecnormalize_best.json
  copy_sets "$FINAL_SETS" -final model.zip vecnormalize.json
}

benchmark() {
  local scen=(thesis-6 thesis-7 thesis-8 thesis-9 thesis-10 thesis-11 thesis-12 thesis-13 thesis-14 thesis-15
              sticky-steps mismatch-mass-heavy mismatch-mass-light mismatch-ps-high mismatch-ps-low)
  nice -n 10 $PMA benchmark --agent results/plain-seeds/joint-ppo-n256-seed* results/plain-seeds/joint-ppo-n256-4M-seed* \
                results/residual-seeds/joint-ppo-residual-cw-seed* results/residual-seeds/joint-ppo-residual-cw-16k-seed* \
                results/residual-agent/joint-ppo-residual-basis-seed* results/final-model-records/joint-ppo-residual-basis-final-seed* \
                results/plain-seeds/joint-ppo-n256-8M-l1-seed* results/final-model-records/joint-ppo-n256-8M-l1-final-seed* \
                results/plain-seeds/joint-ppo-n256-8M-l1rate-seed* results/final-model-records/joint-ppo-n256-8M-l1rate-final-seed* \
                results/plain-seeds/joint-ppo-n256-8M-l1sine-fs4-seed* \
                results/plain-seeds/joint-ppo-n256-12M-l1sine-fs4-seed* results/final-model-records/joint-ppo-n256-12M-l1sine-fs4-final-seed* \
                results/plain-agent/joint-ppo-n256-12M-l1sine-fs4-ms6-seed* results/final-model-records/joint-ppo-n256-12M-l1sine-fs4-ms6-final-seed* \
    --baselines flatness-oracle flatness-nominal pid flatness-oracle@10ms flatness-nominal@10ms pid@10ms \
                results/sweeps/flatness-nominal-10ms-tuned results/sweeps/pid-10ms-tuned \
                results/sweeps/flatness-nominal-1ms-tuned results/sweeps/pid-1ms-tuned \
                results/sweeps/flatness-oracle-1ms-tuned \
    --scenarios "${scen[@]}" --seeds 0 1 2 --out docs/benchmark/seeds --plot-scenario thesis-7 thesis-10 \
    --jobs 2 --no-progress > /dev/null
  # every seed's evaluation rows on their own, next to its model
  python - <<'PY'
import csv
from pathlib import Path
rows = list(csv.DictReader(open("docs/benchmark/seeds/runs.csv")))
for d in sorted(Path("results").glob("*/joint-ppo-*-seed*")):
    mine = [r for r in rows if r["policy"] == d.name]
    if not mine:  # a folder of another study (the frame stack's)
        continue
    with open(d / "benchmark.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(mine)
PY
  python scripts/training_table.py results/plain-agent results/plain-seeds results/residual-agent results/residual-seeds results/final-model-records | grep -E "^\|( agent |---| joint-ppo-n256| joint-ppo-residual-cw| joint-ppo-residual-basis)" \
    > docs/benchmark/seeds/training.md
}

case "${1:-all}" in
  sweeps) sweeps ;;
  copy) copy ;;
  benchmark) benchmark ;;
  all) sweeps; copy; benchmark ;;
  *) echo "usage: $0 [sweeps|copy|benchmark|all]" >&2; exit 2 ;;
esac
