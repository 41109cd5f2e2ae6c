"""The residual agent's targets from a benchmark's runs.csv: RMS error (t >= 0.5 s) over the nominal and
the oracle flatness controllers' per thesis joint scenario, and the total variation of U over the
nominal controller's on the constant set points (thesis-8, 9, 11).

Usage: python scripts/residual_targets.py [RUNS_CSV] [AGENT ...]
(default: docs/benchmark/runs.csv joint-ppo-residual). One agent: a row per scenario. Several (the
seeds of a configuration): a row per agent with whether it meets every target, and a last row with
the mean over the agents per scenario.
"""

from __future__ import annotations

import csv
import sys

import numpy as np

KEY = "rms_error_from_0.5s"
SCENARIOS = [f"thesis-{k}" for k in range(6, 16)]
HOLDS = ("thesis-8", "thesis-9", "thesis-11")
BASELINES = ("flatness-nominal", "flatness-oracle")


def figures(agent: dict, nominal: dict, oracle: dict) -> dict:
    """Per scenario: (RMS / nominal's, RMS / oracle's, TV of U / nominal's, ended early), from rows
    (scenario -> benchmark row, numbers or their CSV text) of the agent and the two controllers."""
    out = {}
    for s in SCENARIOS:
        a, n, o = agent[s], nominal[s], oracle[s]
        ended, rms = float(a["terminated"]) > 0, float(a[KEY])
        if ended and not np.isfinite(rms):  # ended before the error's window opened, or non-finite
            rms = np.inf
        out[s] = (rms / float(n[KEY]), rms / float(o[KEY]),
                  float(a["total_variation_u"]) / float(n["total_variation_u"]), ended)
    return out


def met(f: dict) -> bool:
    """Whether the figures ``f`` meet every residual target."""
    below = all(f[s][0] < 1 for s in SCENARIOS if s != "thesis-8")
    smooth = all(f[s][2] <= 3 for s in HOLDS)
    return below and f["thesis-8"][1] <= 2 and smooth and not any(v[3] for v in f.values())


def rows_of(g: dict, policy: str) -> dict:
    """scenario -> row of ``policy`` in a runs.csv read as {(policy, scenario): row}."""
    return {s: g[(policy, s)] for s in SCENARIOS}


def main(path: str = "docs/benchmark/runs.csv", *agents: str) -> None:
    g = {(r["policy"], r["scenario"]): r for r in csv.DictReader(open(path))}
    agents = agents or ("joint-ppo-residual",)
    if len(agents) == 1:
        print("| scenario | RMS / nominal's | RMS / oracle's | total variation of U / nominal's |")
        print("|---|---|---|---|")
        for s, (rn, ro, tv, _) in figures(*(rows_of(g, p) for p in (agents[0], *BASELINES))).items():
            print(f"| {s} | {rn:.2f} | {ro:.2f} | {tv:.1f} |")
        return
    short = [s.removeprefix("thesis-") for s in SCENARIOS if s != "thesis-8"]
    print(f"| agent | RMS / nominal's on thesis-{', '.join(short)} | thesis-8 / oracle | "
          "TV of U / nominal's on 8, 9, 11 | early ends | every target |")
    print("|---|---|---|---|---|---|")
    rows = {a: figures(*(rows_of(g, p) for p in (a, *BASELINES))) for a in agents}
    mean = {s: tuple(sum(rows[a][s][i] for a in agents) / len(agents) for i in range(3))
            + (any(rows[a][s][3] for a in agents),) for s in SCENARIOS}
    for name, f in [*rows.items(), (f"mean of the {len(agents)}", mean)]:
        print(f"| {name} | {', '.join(f'{f[s][0]:.2f}' for s in SCENARIOS if s != 'thesis-8')} | "
              f"{f['thesis-8'][1]:.2f} | {', '.join(f'{f[s][2]:.1f}' for s in HOLDS)} | "
              f"{sum(v[3] for v in f.values())} | {'met' if met(f) else 'not met'} |")


if __name__ == "__main__":
    main(*sys.argv[1:])
