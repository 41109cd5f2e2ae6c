"""Another estimator for the Karnopp velocity threshold: windows that start in stick.

In stick the velocity is exactly zero, so a window started at the last stuck sample of a stick
phase has a start state with no free velocity: (measured pressure, the phase's mean length, 0).
Each window runs open loop on the recorded voltage to the end of the next stick phase, and the
threshold is the grid point (0.3 ... 3 x the truth, 61 points) with the least squared length error
summed over the windows. Every other parameter is given at the rig's true value (the best case);
the stick phases are taken from the noise-free recording (at least 5 ms with the length unchanged),
which a real rig would have to detect. Rigs of ``tests/test_sysid.py::draw_rig``, seeds 100-109,
steps of 0.8 V held 0.1 s, length noise 10 um (5 um steps), pressure noise 200 Pa (50 Pa steps).

Run: ``python benchmarks/identify_velocity_threshold_stick_windows.py [--true-pressure]
[--longest STEPS]`` (``--true-pressure``: the window's start pressure without noise; ``--longest``:
windows of at most that many 1 ms steps, default 1500). About a minute on one core.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from identify_velocity_threshold import stick_phases  # noqa: E402  (this folder: the script's own)
from test_sysid import draw_rig  # noqa: E402

from pma_gym.model.sensors import Sensors  # noqa: E402
from pma_gym.sysid.excitation import read_sensors, record, steps  # noqa: E402
from pma_gym.sysid.simulate import param_table, simulate_windows  # noqa: E402

DT, DURATION = 1e-3, 10.0
GRID = np.exp(np.linspace(np.log(0.3), np.log(3.0), 61))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--true-pressure", action="store_true", help="start each window at the true pressure")
    ap.add_argument("--longest", type=int, default=1500, help="longest window in 1 ms steps (default 1500)")
    args = ap.parse_args()
    if args.longest < 1:
        ap.error(f"--longest {args.longest} must be at least 1")
    hits = 0
    for seed in range(100, 110):
        true, rng = draw_rig(seed)
        clean = record("length", steps(0.8, DURATION, DT, seed, 0.1), true, DT)
        meas = read_sensors({k: clean[k] for k in ("t", "u", "p", "z")},
                            Sensors(pressure_noise=200.0, pressure_resolution=50.0, length_noise=1e-5,
                                    length_resolution=5e-6), rng)
        sets = param_table([true.with_changes(zdot_thr=true.zdot_thr * f) for f in GRID])
        cost, used = np.zeros(len(GRID)), 0
        phases = stick_phases(clean["z"])
        for a, b in zip(phases[:-1], phases[1:], strict=False):
            k0, k1 = a[-1], b[-1]
            if k1 - k0 > args.longest:
                continue
            p0 = (clean if args.true_pressure else meas)["p"][k0]
            x0 = np.array([[p0] * len(GRID), [np.mean(meas["z"][a])] * len(GRID), [0.0] * len(GRID)])
            u = np.repeat(clean["u"][k0:k1, None], len(GRID), 1)
            z = simulate_windows("length", sets, x0, u, DT)[1, 1:]
            r = z - meas["z"][k0 + 1:k1 + 1, None]
            if np.all(np.isfinite(r)):
                cost, used = cost + np.sum(r * r, axis=0), used + 1
        best = GRID[int(np.argmin(cost))]
        hits += abs(best - 1) < 0.10
        print(f"seed {seed}: {len(phases)} stick phases, {used} windows, estimate {best:.3f} x truth",
              flush=True)
    print(f"within 10 % on {hits}/10 ({'true' if args.true_pressure else 'measured'} start pressure, "
          f"windows of at most {args.longest} steps)")


if __name__ == "__main__":
    main()
