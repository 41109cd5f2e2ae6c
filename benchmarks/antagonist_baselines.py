"""The antagonistic joint's controllers on every catalogue run (docs/model.md 11.9): the MIMO
flatness controller with oracle and with nominal knowledge (measured theta'', angle-first rule)
and the tuned MIMO PID (``baselines.antagonist_pid.TUNED``), physical valve, exact state, 1 ms.

Columns: RMS and peak angle error over the run's window [mrad], the largest co-contraction
(pressure-sum) error [% of its reference], the total variation of u1 and u2 [V], the early end
(the time the state left the muscles' branch, or "-").
Run: ``python benchmarks/antagonist_baselines.py`` (a few minutes).
"""

from __future__ import annotations

import math

from baselines.antagonist import AntagonistFlatness
from baselines.antagonist_pid import AntagonistPID
from pma_gym.antagonist_runs import figures, simulate
from pma_gym.scenarios.antagonist import ANTAGONIST_RUNS


def controllers() -> dict:
    """Each controller by name, made fresh (the PID keeps integrators)."""
    return {"flatness, oracle": lambda: AntagonistFlatness(knowledge="oracle"),
            "flatness, nominal": lambda: AntagonistFlatness(knowledge="nominal"),
            "PID, tuned": AntagonistPID}


def table() -> list[str]:
    """The Markdown table: one row per run and controller."""
    runs = list(ANTAGONIST_RUNS.values())
    out = ["| run | controller | rms / peak [mrad] | largest co-contraction error [%] | TV u1 / u2 [V] "
           "| early end |",
           "|---|---|---|---|---|---|"]
    results = {name: simulate(runs, make()) for name, make in controllers().items()}
    for i, run in enumerate(runs):
        for name, trace in results.items():
            f = figures(trace, i)
            end = "-" if math.isinf(f["end"]) else f"{f['end']:.3f} s"
            out.append(f"| {run.name} | {name} | {f['rms']:.3g} / {f['max']:.3g} | {f['y2_err']:.2g} | "
                       f"{f['tv_u1']:.3g} / {f['tv_u2']:.3g} | {end} |")
    return out


if __name__ == "__main__":
    print("\n".join(table()))
