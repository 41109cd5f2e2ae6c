"""Agent steps per second of the residual agent's env: the batched ``ResidualVecEnv`` against SB3's
``DummyVecEnv`` over single ``ResidualWrapper`` envs (what residual agents trained on before), the
same N, rule and random actions, measured in one run.

Usage: python benchmarks/residual_speed.py [N ...]   (default: 16 256)
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
from stable_baselines3.common.env_util import make_vec_env

from train.residual_vec import make_residual_vec_env
from train.wrappers import make_env

ENV = "pma_gym/PMAJoint-v0"
RULE = {"scale": 1.0, "rate": 20.0, "deadband": 0.1, "nominal": {"ms": 0.75}}


def rate(venv, steps: int) -> float:
    """Agent steps per second over ``steps`` calls (after a warm-up)."""
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps + 20, venv.num_envs, 1)).astype(np.float32)
    for a in actions[:20]:
        venv.step(a)
    t0 = time.perf_counter()
    for a in actions[20:]:
        venv.step(a)
    return steps * venv.num_envs / (time.perf_counter() - t0)


def main(sizes: list[int]) -> None:
    print(f"load average {os.getloadavg()[0]:.2f}; agent step 10 ms = 10 plant steps of 1 ms")
    print("| N | ResidualVecEnv, agent steps/s | DummyVecEnv of ResidualWrapper | ratio |")
    print("|---|---|---|---|")
    for n in sizes:
        ours = rate(make_residual_vec_env(ENV, n, RULE, seed=0, scenario="random"), max(20, 20_000 // n))
        base = rate(make_vec_env(lambda: make_env(ENV, "random", 0.01, RULE), n_envs=n, seed=0), 40)
        print(f"| {n} | {ours:,.0f} | {base:,.0f} | {ours / base:.1f}x |", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [16, 256])
