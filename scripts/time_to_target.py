"""Wall minutes of training until an agent meets the benchmark targets on the thesis joint scenarios.

Every checkpoint a training kept (``checkpoints/``: model, JSON statistics and ``progress.csv`` with
the wall time at each) is benchmarked on thesis-6 ... thesis-15 next to the flatness controllers,
and the targets are checked:

* plain agents: the IQM over the ten scenarios of its RMS error (t >= 0.5 s) over the nominal
  flatness controller's at most 1.5, at most 3x the oracle's on every scenario, no early end;
* residual agents: below the nominal controller's RMS error on every scenario but thesis-8, within
  2x the oracle's on thesis-8, and a total variation of U at most 3x the nominal controller's on the
  constant set points thesis-8, 9 and 11.

Prints one line per checkpoint and the first one that meets every target (its wall minutes are
those of the training run, as ``progress.csv`` recorded them).

With ``--best-and-final`` it checks the folder's best model (by evaluation reward) and final model
instead of the checkpoints (for a training too short to have kept one).

Usage: python scripts/time_to_target.py AGENT_DIR [AGENT_DIR ...] [--every N] [--best-and-final]
"""

from __future__ import annotations

import argparse
import csv
import shutil
import tempfile
from pathlib import Path

import numpy as np
import yaml
from residual_targets import HOLDS, SCENARIOS, figures, met  # the residual targets, checked once

from pma_gym.apps.benchmark import run_benchmark
from pma_gym.apps.stats import iqm


def targets(agent: dict, nominal: dict, oracle: dict, residual: bool) -> tuple[bool, str]:
    """(all met, a summary) for one agent's rows against the baselines' (scenario -> row)."""
    f = figures(agent, nominal, oracle)  # per scenario: / nominal, / oracle, TV / nominal, ended
    ended = sum(v[3] for v in f.values())
    if not residual:
        score = iqm(np.array([[f[s][0] for s in SCENARIOS]]))
        worst = max(SCENARIOS, key=lambda s: f[s][1])
        ok = score <= 1.5 and f[worst][1] <= 3.0 and ended == 0
        return ok, f"IQM ratio {score:.3g}, worst vs oracle {f[worst][1]:.3g} ({worst}), {ended} ended early"
    above = [s for s in SCENARIOS if s != "thesis-8" and f[s][0] >= 1.0]
    return met(f), (f"not below nominal on {above or 'none'}, thesis-8 {f['thesis-8'][1]:.3g}x oracle, "
                    f"TV of U {', '.join(f'{f[s][2]:.2g}' for s in HOLDS)}x nominal, {ended} ended early")


def checkpoints(folder: Path) -> list[tuple[int, float, Path, Path | None]]:
    """(steps, wall s, model zip, statistics json) of every checkpoint of a training folder."""
    d = folder / "checkpoints"
    if not (d / "progress.csv").is_file():
        raise SystemExit(f"{folder}: no checkpoints/progress.csv (a training from before it was written?)")
    out = []
    for steps, wall in csv.reader(open(d / "progress.csv")):
        model = next(d.glob(f"*_{steps}_steps.zip"))
        stats = d / f"vecnormalize_{steps}_steps.json"
        out.append((int(steps), float(wall), model, stats if stats.is_file() else None))
    return out


def check(agent: Path, which: str, nominal: dict, oracle: dict, residual: bool) -> tuple[bool, str]:
    """``targets`` for the ``which`` model ("best" or "final") of the agent folder ``agent``."""
    rows, _ = run_benchmark([str(agent)], SCENARIOS, [0], which=which, progress=False)
    return targets({r["scenario"]: r for r in rows}, nominal, oracle, residual)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("agents", nargs="+", help="training output folders (with checkpoints/)")
    p.add_argument("--every", type=int, default=1, help="benchmark every N-th checkpoint (default 1)")
    p.add_argument("--best-and-final", action="store_true",
                   help="check the best and the final model instead of the checkpoints")
    args = p.parse_args()
    if args.every < 1:
        p.error(f"--every {args.every} must be at least 1")
    base, _ = run_benchmark(["flatness-nominal", "flatness-oracle"], SCENARIOS, [0], progress=False)
    nominal = {r["scenario"]: r for r in base if r["policy"] == "flatness-nominal"}
    oracle = {r["scenario"]: r for r in base if r["policy"] == "flatness-oracle"}
    for folder in map(Path, args.agents):
        residual = bool(yaml.safe_load((folder / "config.yml").read_text()).get("residual"))
        if args.best_and_final:
            for which in ("best", "final"):
                ok, text = check(folder, which, nominal, oracle, residual)
                print(f"{folder.name} {which} model: {'MET' if ok else 'not met'}; {text}", flush=True)
            continue
        first = None
        for steps, wall, model, stats in checkpoints(folder)[args.every - 1::args.every]:
            with tempfile.TemporaryDirectory() as tmp:
                agent = Path(tmp) / folder.name
                agent.mkdir()
                shutil.copy(folder / "config.yml", agent / "config.yml")
                shutil.copy(model, agent / "model.zip")
                if stats is not None:
                    shutil.copy(stats, agent / "vecnormalize.json")
                ok, text = check(agent, "final", nominal, oracle, residual)
            verdict = "MET" if ok else "not met"
            print(f"{folder.name} {steps:>9} steps {wall / 60:6.1f} min: {verdict}; {text}", flush=True)
            if ok and first is None:
                first = (steps, wall)
        print(f"{folder.name}: " + (f"targets first met at {first[0]} steps, {first[1] / 60:.1f} wall minutes"
                                    if first else "targets not met at any checkpoint"), flush=True)


if __name__ == "__main__":
    main()
