"""A hand-made schedule on the residual basis rule, against the residual agent's targets.

The basis rule (``train.residual``) blends the nominal flatness controller toward one with faster
poles: U = U_nominal + w * (U_basis - U_nominal). This script holds the weight w for 10 ms as an
agent does and sets it by hand: w = 1 while the reference moves or the error exceeds a band, w = 0
otherwise. It shows what a residual agent on that rule would have to learn to meet the targets, and
that they can be met at all. The fixed weights w = 0 (the nominal controller) and w = 1 (the faster
controller alone) are printed beside it.

Usage: python scripts/residual_schedule.py [POLE] [BAND_RAD]   (default: -35 1/s, 0.02 rad)
"""

from __future__ import annotations

import sys

import numpy as np
from residual_targets import HOLDS, SCENARIOS, figures, met  # the residual targets, checked once

from baselines import specs as baseline_specs
from pma_gym.apps.benchmark import resolve
from pma_gym.evaluation import run_one
from pma_gym.plants import PLANTS
from train.residual import NominalVoltages, ResidualRule, nominal_controller

ERROR_SCALE = PLANTS["joint"].output_scale[5]  # the observation's error entry is error / this
HOLD = 10  # plant steps of 1 ms per agent step


class Schedule:
    """The basis rule with its weight set by hand every 10 ms (``w=None``: the schedule)."""

    def __init__(self, pole: float, band: float, w: float | None) -> None:
        self.rule = ResidualRule(scale=1.0, basis=(pole,) * 3)
        self.ctrl = NominalVoltages(nominal_controller("joint", {"ms": 0.75}), self.rule)
        self.band, self.w = band, w

    def reset(self, env=None) -> None:
        self.ctrl.reset(env)
        self.k, self.c = 0, 0.0

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        u_nom, du = self.ctrl.act(obs, info)
        if self.k % HOLD == 0:
            moving = abs(obs[5]) > 0  # the reference's rate
            big = abs(obs[3]) * ERROR_SCALE > self.band
            self.c = self.w if self.w is not None else float(moving or big)
        self.k += 1
        u = self.rule.voltage(u_nom, self.c, du)
        return np.array([np.clip(u, -self.ctrl.u_max, self.ctrl.u_max)], dtype=np.float32)


def evaluate(make) -> dict:
    out = {}
    for name in SCENARIOS:
        scenario = resolve(name, 0)
        row, _ = run_one(make(scenario), scenario, 0)
        out[name] = row
    return out


def main(pole: float = -35.0, band: float = 0.02) -> None:
    nominal = evaluate(lambda s: baseline_specs.build("flatness-nominal", s))
    oracle = evaluate(lambda s: baseline_specs.build("flatness-oracle", s))
    print(f"basis pole {pole:g} 1/s, error band {band:g} rad, weight held 10 ms")
    print("| weight | RMS / nominal's, thesis-6 ... 15 | thesis-8 / oracle | TV of U / nominal's on 8, 9, 11 "
          "| early ends | targets |")
    print("|---|---|---|---|---|---|")
    for label, w in (("0 (nominal)", 0.0), ("1 (basis alone)", 1.0), ("schedule", None)):
        r = evaluate(lambda s, w=w: Schedule(pole, band, w))
        f = figures(r, nominal, oracle)
        print(f"| {label} | {', '.join(f'{f[s][0]:.2f}' for s in SCENARIOS)} | {f['thesis-8'][1]:.2f} | "
              f"{', '.join(f'{f[s][2]:.1f}' for s in HOLDS)} | {sum(v[3] for v in f.values())} | "
              f"{'all met' if met(f) else 'not all'} |")
    for name in ("thesis-9", "thesis-11"):  # where the nominal controller's error comes from
        scenario = resolve(name, 0)
        _, traj = run_one(baseline_specs.build("flatness-nominal", scenario), scenario, 0)
        at = {t: traj.error[np.searchsorted(traj.t, t) - 1] for t in (1.0, 3.0, 5.99, 9.0)}
        print(f"nominal controller on {name}: error "
              + ", ".join(f"{v * 1e3:.2f} mrad at {t:g} s" for t, v in at.items()))


if __name__ == "__main__":
    main(*(float(a) for a in sys.argv[1:3]))
