"""Tune the antagonistic joint's MIMO PID (``baselines.antagonist_pid``) by a grid search over
catalogue runs, all candidates in one batch of the model-loop runner (docs/model.md 11.9).

Grid: kp, kd/kp, ki/kp, the inner pressure gain kv; km held. Score of a candidate: the mean over
the tuning runs of the RMS angle error [mrad] plus 0.01 x the mean total variation of both
voltages [V] (a tie-break against chatter); a candidate with an early end in any run is out.
Prints the best candidates; ``TUNED`` in the baseline holds the winner.
Run: ``python benchmarks/antagonist_pid_tune.py`` (a few minutes).
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from baselines.antagonist_pid import TUNED, AntagonistPID
from pma_gym.antagonist_runs import figures, simulate
from pma_gym.scenarios.antagonist import ANTAGONIST_RUNS

TUNING_RUNS = ("antagonist-step", "antagonist-sine", "antagonist-mass", "antagonist-cocon", "antagonist-fast")
# the last of six rounds (this one 36 candidates), each centred on the best of the one before
# (from kp 4e5 ... 2.5e6, kd/kp 0.04 ... 0.08, ki/kp 4 ... 20, kv 1e-4 ... 3e-4; kp 4e7 and kv 2e-3
# did worse)
GRID = {"kp": (1.2e7, 1.5e7, 1.8e7), "kd_ratio": (0.03, 0.04, 0.05, 0.06), "ki_ratio": (160.0, 320.0, 640.0),
        "kv": (1e-3,)}


def search(names: tuple[str, ...] = TUNING_RUNS) -> list[tuple[float, dict]]:
    """Every grid candidate's score on the runs ``names``, best first."""
    cands = [dict(zip(GRID, c, strict=True)) for c in itertools.product(*GRID.values())]
    runs = [ANTAGONIST_RUNS[n] for n in names]
    batch = [r for _ in cands for r in runs]
    gains = {k: np.repeat([c[k] for c in cands], len(runs)) for k in ("kp", "kv")}
    kd = np.repeat([c["kp"] * c["kd_ratio"] for c in cands], len(runs))
    ki = np.repeat([c["kp"] * c["ki_ratio"] for c in cands], len(runs))
    trace = simulate(batch, AntagonistPID(kp=gains["kp"], ki=ki, kd=kd, km=TUNED["km"], kv=gains["kv"]))
    out = []
    for j, cand in enumerate(cands):
        figs = [figures(trace, j * len(runs) + i) for i in range(len(runs))]
        ended = any(np.isfinite(f["end"]) for f in figs)
        score = np.mean([f["rms"] for f in figs]) + 0.01 * np.mean([f["tv_u1"] + f["tv_u2"] for f in figs])
        gains = {"kp": cand["kp"], "kd": cand["kp"] * cand["kd_ratio"], "ki": cand["kp"] * cand["ki_ratio"],
                 "kv": cand["kv"]}
        out.append((np.inf if ended else float(score), gains))
    return sorted(out, key=lambda s: s[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--top", type=int, default=5, help="candidates to print (default 5)")
    args = parser.parse_args()
    for score, gains in search()[: args.top]:
        print(f"score {score:.3f}: " + ", ".join(f"{k} = {v:.3g}" for k, v in gains.items()))


if __name__ == "__main__":
    main()
