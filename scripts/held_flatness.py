"""Oracle flatness control on thesis-7 with its voltage held for 10 ms, two ways (docs/benchmark/README).

Prints the RMS angle error for t >= 0.5 s of: the 1 ms env with the voltage recomputed every step;
the 1 ms env with it held 10 steps (how the benchmark runs a 10 ms agent); the ``dt = 0.01,
substeps = 10`` env the plain agents trained on. Usage: python scripts/held_flatness.py
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import pma_gym  # noqa: F401
from baselines import FlatnessController


def run(dt: float, substeps: int, hold: int) -> float:
    env = gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7", dt=dt, substeps=substeps)
    ctrl = FlatnessController("joint")
    obs, info = env.reset(seed=0)
    ctrl.reset(env.unwrapped)
    t, err, k, done = [], [], 0, False
    while not done:
        if k % hold == 0:
            u = ctrl.act(obs, info)
        obs, _, te, tr, info = env.step(u)
        k += 1
        t.append(info["t"])
        err.append(info["error"])
        done = te or tr
    t, err = np.array(t), np.array(err)
    return float(np.sqrt(np.mean(err[t >= 0.5] ** 2)))


if __name__ == "__main__":
    print(f"1 ms env, every step:        {run(1e-3, 1, 1):.9f} rad")
    print(f"1 ms env, held 10 steps:     {run(1e-3, 1, 10):.9f} rad")
    print(f"dt=0.01, substeps=10 env:    {run(1e-2, 10, 1):.9f} rad")
