"""Print the Markdown table of the trained agents in the given study folders of results/ (from each
config.yml and evaluations.npz), sorted by agent name.

Usage: python scripts/training_table.py [FOLDER ...]   (default: results/rl-benchmark)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml


def main(*roots: str) -> None:
    print("| agent | algo | residual | seed | control period | steps done | wall [min] | CPU [min] "
          "| steps/s (wall) | best eval reward (at step) | last eval reward | git revision |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    configs = [p for root in roots or ("results/rl-benchmark",) for p in Path(root).glob("*/config.yml")]
    for cfg_path in sorted(configs, key=lambda p: p.parent.name):
        c = yaml.safe_load(cfg_path.read_text())
        hp = c["hyperparams"]
        ev = cfg_path.parent / "evaluations.npz"
        best = last = "—"
        if ev.is_file():
            e = np.load(ev)
            m = e["results"].mean(axis=1)
            k = int(np.argmax(m))
            best, last = f"{m[k]:.3g} ({int(e['timesteps'][k])})", f"{m[-1]:.3g}"
        cpu = c.get("cpu_time_s")
        cpu = "—" if cpu is None else f"{cpu / 60:.1f}"
        wall, done = c.get("wall_time_s"), c.get("timesteps_done")
        rate = f"{done / wall:,.0f}" if wall and done else "—"
        print(f"| {cfg_path.parent.name} | {c['algo']} | {c['residual']} | {c['seed']} "
              f"| {hp.get('control_period', 0.01) * 1e3:g} ms | {c.get('timesteps_done', '—')} "
              f"| {c.get('wall_time_s', float('nan')) / 60:.1f} | {cpu} | {rate} "
              f"| {best} | {last} | {str(c.get('git_revision', '?'))[:10]} |")


if __name__ == "__main__":
    main(*sys.argv[1:])
