"""The flatness controller on a realistic rig: noisy, delayed sensors, no velocity sensor, a slow
valve; an extended-state observer estimates the rates from the readings. Against the same
controller reading the exact state, on thesis experiment 2 (length plant, mass steps).

    python examples/rig_observer.py --out out/examples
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

SCENARIO = "thesis-2"


def run(rig: bool, steps: int | None) -> dict[str, np.ndarray]:
    """One episode; the true output, the measured one (the true one on the ideal rig), the reference."""
    kwargs = {"sensors": "realistic", "valve_dynamics": "realistic"} if rig else {}
    env = gym.make("pma_gym/PMALength-v0", scenario=SCENARIO, **kwargs)
    controller = FlatnessController(plant="length", observer="eso" if rig else None)
    obs, info = env.reset(seed=0)
    controller.reset(env.unwrapped)
    rows, done = [], False
    while not done and (steps is None or len(rows) < steps):
        obs, _, terminated, truncated, info = env.step(controller.act(obs, info))
        rows.append((info["t"], info["y"], info.get("y_meas", info["y"]), info["ref_output"][0]))
        done = terminated or truncated
    return dict(zip(("t", "y", "y_meas", "ref"), map(np.array, zip(*rows, strict=True)), strict=True))


def main() -> None:
    args = parse_args(__doc__)
    steps = 1000 if args.quick else None  # the first second, or the whole 9 s
    runs = {"exact state": run(False, steps), "rig + observer": run(True, steps)}
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for name, r in runs.items():
        after = r["t"] >= 0.5
        rms = np.sqrt(np.mean((r["y"] - r["ref"])[after] ** 2))
        print(f"{SCENARIO}, {name}: RMS error from 0.5 s on {rms * 1e3:.3f} mm")
        ax[0].plot(r["t"], (r["y"] - r["ref"]) * 1e3, label=name)
    rig = runs["rig + observer"]
    ax[1].plot(rig["t"], rig["y_meas"] * 1e3, lw=0.5, label="measured (rig)")
    ax[1].plot(rig["t"], rig["y"] * 1e3, label="true (rig)")
    ax[0].set_ylabel("error [mm]")
    ax[1].set_ylabel("z [mm]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.legend()
    path = args.out / f"rig_observer_{SCENARIO}.png"
    fig.savefig(path, dpi=80)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
