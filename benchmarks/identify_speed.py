"""Fit time, and simulated steps/s of the batched Jacobian against a plain loop over the single env.

The batched Jacobian simulates the 1 + 2*(n_params + 3) parameter/start-state sets of every window
in one batch; the loop runs the same sets one after another through ``gym.make`` env steps with
the same voltages (``reset(options={"state": ...})`` at each window start).
Run: ``python benchmarks/identify_speed.py``.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import pma_gym  # noqa: F401  (registers the envs)
from pma_gym.model.sensors import Sensors
from pma_gym.params import PMAParams
from pma_gym.sysid.data import check_recording
from pma_gym.sysid.excitation import excitation, read_sensors, record
from pma_gym.sysid.fit import fit, noise_std
from pma_gym.sysid.problem import Problem

NAMES = ["c", "chi", "K", "C", "F_thr", "zdot_thr"]


def main() -> None:
    nominal = PMAParams()
    true = nominal.with_changes(c=1.3e-7, chi=1.0, K=52.0, C=14.0, F_thr=0.35)
    rng = np.random.default_rng(0)
    cols = record("length", excitation("steps", 0.8, 10.0, 1e-3, 0), true, 1e-3)
    cols = read_sensors(cols, Sensors(pressure_noise=200.0, pressure_resolution=50.0, length_noise=1e-5,
                                      length_resolution=5e-6), rng)
    rec = check_recording("length", cols, nominal, 5.0, len(NAMES))
    t0 = time.perf_counter()
    res = fit(rec, NAMES, nominal)
    print(f"fit of {NAMES} to 10 s: {time.perf_counter() - t0:.2f} s, {res.nfev} evaluations, "
          f"{res.plant_steps / max(res.seconds_simulating, 1e-9):.3g} simulated steps/s inside the fit")
    prob = Problem(rec, NAMES, nominal, 0.1, (noise_std(rec.p), noise_std(rec.z)), "auto", "karnopp")
    theta = np.zeros(len(NAMES))
    a = prob.start_states(theta)
    n_sets = 1 + 2 * (len(NAMES) + 3)
    steps = n_sets * prob.nw * prob.w
    prob.jac(theta)  # warm
    t0 = time.perf_counter()
    prob.jac(theta)
    t_batch = time.perf_counter() - t0
    x0 = prob.states(a)
    sets = [prob.params_of(theta)] * n_sets
    envs = {}
    t0 = time.perf_counter()
    done = 0
    for j, par in enumerate(sets):
        key = j if j < 2 * len(NAMES) + 1 else "nominal"
        if key not in envs:
            envs[key] = gym.make("pma_gym/PMALength-v0", params=par.as_dict())
        env = envs[key]
        for w in range(prob.nw):
            env.reset(options={"state": tuple(x0[:, w])})
            for k in range(prob.w):
                _, _, term, trunc, _ = env.step(np.array([prob.u[k, w]], dtype=np.float32))
                done += 1
                if term or trunc:
                    break
    t_loop = time.perf_counter() - t0
    print(f"one Jacobian ({n_sets} sets x {prob.nw} windows x {prob.w} steps = {steps} plant steps):")
    print(f"  batched: {t_batch * 1e3:.1f} ms, {steps / t_batch:.3g} steps/s")
    print(f"  plain loop over gym.make single env: {t_loop * 1e3:.0f} ms, {done / t_loop:.3g} steps/s")
    print(f"  ratio (steps/s): {(steps / t_batch) / (done / t_loop):.1f} x")


if __name__ == "__main__":
    main()
