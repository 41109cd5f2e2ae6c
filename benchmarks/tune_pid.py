"""Grid search behind ``baselines.pid.DEFAULT_GAINS`` (run: ``python benchmarks/tune_pid.py``).

Nominal plant, no parameter steps: length plant ms = 1.0 kg (Table 4.1), joint ms = 0.75 kg (the
thesis joint mass), Karnopp friction, thesis valve, 1 ms steps, 3 s from rest at 0.065 m to the
thesis set point (0.060 m / 0.9 rad). Score: RMS output error (m or rad) over [0.5, 3] s, +1 if
the run leaves the working range, summed over the nominal mass and the other mass of the thesis
experiments (1.5 kg length, 0.5 kg joint: the feed-forward then misses and only the integral
removes the offset, so Ki = 0 does not win by default).
Prints the five best gain sets per plant; the best of each plant is ``DEFAULT_GAINS``.

How the grid was found: a first grid (Kp 5e6 ... 5e7 Pa/m) showed that the unstable open loop
(and, for the joint, the positive slope dFext/dz) needs Kp of order 1e7 ... 1e8 Pa/m. The final
grid is the one below: Kp_p in {5e-5, 1e-4, 2e-4} V/Pa, Kp in {2e7, 5e7, 1e8} Pa/m, Kd/Kp in
{0.02, 0.05} s, Ki/Kp in {0, 5, 20} 1/s.
"""

from __future__ import annotations

import itertools

import numpy as np

from baselines.pid import NOMINAL, PID
from pma_gym.plants import plant_kind
from pma_gym.references import Constant
from pma_gym.rollout import rollout
from pma_gym.scenarios import Scenario

KPP = (5e-5, 1e-4, 2e-4)  # V/Pa
KP = (2e7, 5e7, 1e8)  # Pa/m
KD_RATIO = (0.02, 0.05)  # s
KI_RATIO = (0.0, 5.0, 20.0)  # 1/s
#: the nominal mass and the other thesis mass of each plant (length 1.0 / 1.5 kg, joint 0.75 / 0.5 kg)
MASS_FACTORS = {"length": (1.0, 1.5), "joint": (1.0, 2.0 / 3.0)}
SET_POINT = {"length": 0.060, "joint": 0.9}  # m, rad: the held reference


def score(plant: str, gains: tuple[float, float, float, float]) -> float:
    return sum(run(plant, gains, f) for f in MASS_FACTORS[plant])


def run(plant: str, gains: tuple[float, float, float, float], mass_factor: float) -> float:
    ref = Constant(SET_POINT[plant])
    ms = float(NOMINAL[plant].ms) * mass_factor
    scen = Scenario("tune", plant, ref, 3.0, {"ms": ms}, (), 0.065, "karnopp")
    env = plant_kind(plant).env_class()(scenario=scen)
    tr = rollout(env, PID(plant, gains=gains))
    if tr.terminated:
        return 1.0
    m = tr.t >= 0.5
    return float(np.sqrt(np.mean(tr.error[m] ** 2)))  # output units: m or rad


def main() -> None:
    for plant in ("length", "joint"):
        rows = []
        for kpp, kp, kd_r, ki_r in itertools.product(KPP, KP,
                                                     KD_RATIO, KI_RATIO):
            g = (kp, ki_r * kp, kd_r * kp, kpp)
            rows.append((score(plant, g), g))
        rows.sort(key=lambda r: r[0])
        print(f"{plant}: best of {len(rows)} "
              "(score: RMS output error over [0.5, 3] s, nominal + other thesis mass)")
        for s, g in rows[:5]:
            print(f"  {s:.3e}  Kp={g[0]:.3g} Ki={g[1]:.3g} Kd={g[2]:.3g} Kp_p={g[3]:.3g}")


if __name__ == "__main__":
    main()
