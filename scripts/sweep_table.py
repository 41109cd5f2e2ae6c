"""The trials of a `pma-gym sweep --kind hp` folder as a Markdown table, read from each trial's own
training folder (``trials/*/config.yml`` and ``evaluations.npz``), so it works on a sweep that did
not finish (its ``trials.csv`` is written only at the end).

Usage: python scripts/sweep_table.py SWEEP_DIR [KEY ...]   (default keys: the PPO search space)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml

KEYS = ["learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef",
        "log_std_init"]


def row(folder: Path, keys: list[str]) -> list[str]:
    config = yaml.safe_load((folder / "config.yml").read_text())
    hp = config["hyperparams"]
    values = [hp.get(k, hp.get("policy_kwargs", {}).get(k)) for k in keys]
    ev = folder / "evaluations.npz"
    steps, best = "no evaluation", ""
    if ev.is_file():
        d = np.load(ev)
        if len(d["timesteps"]):
            means = d["results"].mean(axis=1)
            at = int(d["timesteps"][means.argmax()])
            steps, best = f"{int(d['timesteps'][-1]):,}", f"{means.max():.3g} at {at:,}"
    wall = config.get("wall_time_s")
    return [folder.name, *(f"{v:.3g}" if isinstance(v, float) else str(v) for v in values), steps, best,
            "stopped before its end" if wall is None else f"{wall:.0f}"]


def main(folder: str, *keys: str) -> None:
    keys = list(keys) or KEYS
    print("| trial | " + " | ".join(keys) + " | last evaluation at | best eval reward | wall [s] |")
    print("|---" * (len(keys) + 4) + "|")
    for trial in sorted((Path(folder) / "trials").iterdir()):
        if (trial / "config.yml").is_file():
            print("| " + " | ".join(row(trial, keys)) + " |")


if __name__ == "__main__":
    main(*sys.argv[1:])
