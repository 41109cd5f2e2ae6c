"""The best case for the Karnopp velocity threshold: can any recording pin it to 10 %?

Each seed draws the rig of ``tests/test_sysid.py::synthetic`` (``draw_rig``: every parameter
20-40 % off Table 4.1) and fits ONLY zdot_thr, every other parameter given at the rig's true value, so
nothing else can take its place. Three excitations: the default random steps (0.8 V held 0.25 s),
the same held 0.1 s (more steps, so more stick entries), and short pulses (+-1.2 V for 30 ms every
0.15 s, alternating); and two length noises (the tests' 10 um, and 1 um with 0.5 um ADC steps);
pressure noise 200 Pa, 50 Pa steps. The threshold acts only where the load enters stick, so each
line also gives the recording's stick phases (at least 5 ms with the true length unchanged). Prints
the error, the 95 % interval as a ratio to the truth, and whether the fit calls it identifiable,
then a summary.

Run: ``python benchmarks/identify_velocity_threshold.py [FIRST_SEED] [LAST_SEED_EXCLUSIVE]``
(default 100 110; about 5 s per fit on one core).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_sysid import NOMINAL, draw_rig  # noqa: E402

from pma_gym.model.sensors import Sensors  # noqa: E402
from pma_gym.sysid.data import check_recording  # noqa: E402
from pma_gym.sysid.excitation import read_sensors, record, steps  # noqa: E402
from pma_gym.sysid.fit import fit  # noqa: E402

DT, DURATION = 1e-3, 10.0


def pulses(amplitude: float = 1.2, width: float = 0.03, period: float = 0.15) -> np.ndarray:
    """+-amplitude [V] for ``width`` s at the start of every ``period`` s, the sign alternating."""
    t = np.arange(int(round(DURATION / DT))) * DT
    sign = np.where((t // period).astype(int) % 2, 1.0, -1.0)
    return np.where(t % period < width, amplitude * sign, 0.0)


def stick_phases(z: np.ndarray, shortest: int = 5) -> list[np.ndarray]:
    """Sample indices of each run of at least ``shortest`` samples with the (noise-free) length
    unchanged."""
    idx = np.flatnonzero(np.diff(z) == 0) + 1
    if idx.size == 0:
        return []
    return [r for r in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if len(r) >= shortest]


EXCITATIONS = {
    "steps": lambda seed: steps(0.8, DURATION, DT, seed, 0.25),
    "short steps": lambda seed: steps(0.8, DURATION, DT, seed, 0.1),
    "pulses": lambda seed: pulses(),
}


def main(first: int = 100, last: int = 110) -> None:
    summary = {}
    for excitation, signal in EXCITATIONS.items():
        for noise in (1e-5, 1e-6):
            hits = ident = 0
            sticks = []
            for seed in range(first, last):
                true, rng = draw_rig(seed)
                u = signal(seed)
                try:
                    cols = record("length", u, true, DT)
                except ValueError as exc:
                    print(f"{excitation} noise {noise * 1e6:g} um seed {seed}: {exc}")
                    continue
                sticks.append(len(stick_phases(cols["z"])))
                cols = read_sensors({k: cols[k] for k in ("t", "u", "p", "z")},
                                    Sensors(pressure_noise=200.0, pressure_resolution=50.0,
                                            length_noise=noise, length_resolution=noise / 2), rng)
                rec = check_recording("length", cols, NOMINAL, 5.0, 1)
                t0 = time.perf_counter()
                e = fit(rec, ["zdot_thr"], true.with_changes(zdot_thr=NOMINAL.zdot_thr), phases=False
                        ).estimates["zdot_thr"]
                err = e.value / true.zdot_thr - 1
                hits += abs(err) < 0.10
                ident += e.identifiable
                interval = (f"[{e.low / true.zdot_thr:.2f}, {e.high / true.zdot_thr:.2f}] x truth"
                            if np.isfinite(e.low) else "no interval")
                print(f"{excitation} noise {noise * 1e6:g} um seed {seed}: {sticks[-1]} stick phases, "
                      f"{100 * err:+.1f} % {interval}, "
                      f"{'identifiable' if e.identifiable else 'not identifiable'} "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)
            summary[excitation, noise] = (hits, ident, sticks)
    n = last - first
    for (excitation, noise), (hits, ident, sticks) in summary.items():
        print(f"{excitation}, length noise {noise * 1e6:g} um: within 10 % on {hits}/{n}, "
              f"reported identifiable on {ident}/{n}, stick phases {min(sticks)}-{max(sticks)}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
