"""How much a 10 s recording can say about the Karnopp velocity threshold, whatever the estimator.

An oracle that knows every other parameter of the rig, its start state and its feedback simulates
the recording exactly for any threshold; the sensor noise (white, std sigma) is all that separates
that simulation from the data. ``pma_gym.sysid.excitation.separation`` gives, for a threshold
f * zdot_thr against the true one,

    D(f) = sum_k ((z_f[k] - z[k]) / sigma_z)^2 + ((p_f[k] - p[k]) / sigma_p)^2,

the noise-free difference of the two recordings in noise variances. Where D(f) < 3.84 for some
factor f at least 10 % off, that factor lies inside the oracle's own 95 % likelihood-ratio
interval: no estimator pins the threshold to 10 % on that recording. The script checks the
factors ``FACTORS`` (0.8 ... 1.2); a rig counted as pinned is one that no checked factor rules
out, so the counts are upper bounds.

Rigs of ``tests/test_sysid.py::draw_rig`` (every parameter 20-40 % off Table 4.1), length noise
10 um and 1 um, pressure noise 200 Pa; the excitations of ``pma-gym excite`` (0.8 V, 10 s) on the
default stabilising feedback (poles -30, -35, -40 1/s), and random steps on a slower one (poles
-15, -35, -40 1/s, 0.3 V: a slower final approach moves each stick entry further). Then, for the
default steps at 1 um, how the same D compares with a 0.1 % change of c, chi or K: what the fit of
the others leaves uncertain (about 1 %) moves the recording far more than the threshold does.

Run: ``python benchmarks/identify_velocity_threshold_information.py [FIRST_SEED]
[LAST_SEED_EXCLUSIVE]`` (default 100 120; about 70 s on one core).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_sysid import LENGTH_NOISE, NOMINAL, PRESSURE_NOISE, draw_rig, synthetic_excitation  # noqa: E402

from pma_gym.sysid.excitation import (  # noqa: E402
    excitation,
    noise_distance,
    record,
    stabilising_feedback,
    steps,
)

DT, DURATION = 1e-3, 10.0
FACTORS = (0.8, 0.85, 0.9, 1.1, 1.15, 1.2)
CHI2_95 = 3.841  # 95 % quantile of chi-square with one degree of freedom
NOISES = (LENGTH_NOISE, 1e-6)  # the tests' length noise, and a finer sensor's [m]
SIGMAS = [{"p": PRESSURE_NOISE, "z": s} for s in NOISES]
FAST, SLOW = (-30.0, -35.0, -40.0), (-15.0, -35.0, -40.0)
EXCITATIONS = {  # name -> (voltage of a seed, feedback poles)
    "random steps 0.8 V held 0.1-0.4 s (the tests')": (synthetic_excitation, FAST),
    "steps 0.8 V held 0.25 s (the default)": (lambda s: steps(0.8, DURATION, DT, s, 0.25), FAST),
    "steps 0.8 V held 0.1 s": (lambda s: steps(0.8, DURATION, DT, s, 0.1), FAST),
    "prbs 0.8 V": (lambda s: excitation("prbs", 0.8, DURATION, DT, s), FAST),
    "chirp 0.8 V": (lambda s: excitation("chirp", 0.8, DURATION, DT, s), FAST),
    "random steps 0.3 V, slower feedback": (lambda s: excitation("random-steps", 0.3, DURATION, DT, s), SLOW),
}


def distances(u: np.ndarray, true, feedback, changes: list[dict], sigmas: list[dict]) -> np.ndarray:
    """D of each change (rows) at each noise (columns): the rig's recording and each changed
    one simulated once (``pma_gym.sysid.excitation.separation``, for many changes and noises)."""
    base = record("length", u, true, DT, feedback)
    others = [record("length", u, true.with_changes(**c), DT, feedback) for c in changes]
    return np.array([[noise_distance(base, o, s) for s in sigmas] for o in others])


def main(first: int = 100, last: int = 120) -> None:
    rows = []
    for name, (signal, poles) in EXCITATIONS.items():
        feedback = stabilising_feedback("length", NOMINAL, poles=poles)
        least = []  # per rig, the least D over FACTORS at each length noise of NOISES
        for seed in range(first, last):
            true, _ = draw_rig(seed)
            changes = [{"zdot_thr": true.zdot_thr * f} for f in FACTORS]
            try:
                least.append(distances(signal(seed), true, feedback, changes, SIGMAS).min(axis=0))
            except ValueError as exc:  # the rig left the working range on this excitation
                print(f"{name}, seed {seed}: {exc}")
        for sigma_z, ds in zip(NOISES, np.array(least).reshape(-1, len(NOISES)).T, strict=True):
            rows.append((name, sigma_z, int(np.sum(ds >= CHI2_95)), len(ds), float(np.median(ds))))
            print(f"{name}, length noise {sigma_z * 1e6:g} um: an oracle pins zdot_thr to 10 % on at most "
                  f"{rows[-1][2]}/{len(ds)} rigs (median least D {rows[-1][4]:.3g})", flush=True)
    print("\n| excitation | length noise | rigs an oracle can pin to 10 % (at most) | median least D |")
    print("|---|---|---|---|")
    for name, sigma_z, pinned, ran, med in rows:
        print(f"| {name} | {sigma_z * 1e6:g} um | {pinned}/{ran} | {med:.3g} |")
    # what the other parameters' uncertainty does to the same recording
    feedback = stabilising_feedback("length", NOMINAL, poles=FAST)
    one = (("zdot_thr", 1.1), ("zdot_thr", 0.9), ("c", 1.001), ("chi", 1.001), ("K", 1.001))
    ds = []  # per rig, D of each change of ``one`` at 1 um
    for seed in range(first, last):
        true, _ = draw_rig(seed)
        changes = [{n: getattr(true, n) * f} for n, f in one]
        ds.append(distances(steps(0.8, DURATION, DT, seed, 0.25), true, feedback, changes, [SIGMAS[1]])[:, 0])
    ds = np.array(ds)
    print("\nsteps 0.8 V held 0.25 s, length noise 1 um: D of one change, median [min, max] over rigs")
    print("| change | median D | min | max |\n|---|---|---|---|")
    for (n, f), v in zip(one, ds.T, strict=True):
        print(f"| {n} x{f:g} | {np.median(v):.3g} | {np.min(v):.3g} | {np.max(v):.3g} |")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
