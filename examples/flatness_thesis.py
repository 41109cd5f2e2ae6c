"""Run the thesis' flatness controller on thesis experiment 6 (joint, mass step) and plot it.

    python examples/flatness_thesis.py --out out/examples
"""

from __future__ import annotations

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt
import numpy as np
from _common import parse_args

import pma_gym  # noqa: F401  (registers the env ids)
from baselines import FlatnessController
from pma_gym.rollout import rollout


def main() -> None:
    args = parse_args(__doc__)
    scenario = "thesis-6"
    env = gym.make("pma_gym/PMAJoint-v0", scenario=scenario)
    if args.quick:  # the first second only
        env = gym.wrappers.TimeLimit(env.unwrapped, max_episode_steps=1000)
    traj = rollout(env, FlatnessController(plant="joint", knowledge="oracle"))

    after = traj.t >= 0.5
    print(f"{scenario}: {traj.t[-1]:.2f} s simulated, RMS error from 0.5 s on "
          f"{np.sqrt(np.mean(traj.error[after] ** 2)):.4f} rad, ended early: {traj.terminated}")

    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
    ax[0].plot(traj.t, traj.y, label="angle")
    ax[0].plot(traj.t, traj.y_ref, "--", label="reference")
    ax[0].set_ylabel("alpha [rad]")
    ax[0].legend()
    ax[1].plot(traj.t, traj.error)
    ax[1].set_ylabel("error [rad]")
    ax[2].plot(traj.t, traj.u)
    ax[2].set_ylabel("U [V]")
    ax[2].set_xlabel("t [s]")
    fig.suptitle(f"oracle flatness controller, {scenario}")
    path = args.out / f"flatness_{scenario}.png"
    fig.savefig(path, dpi=80)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
