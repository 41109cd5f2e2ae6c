"""Reference runs of the antagonistic joint under a controller (docs/model.md 11.6).

A ``Run`` is a reference for the angle, one for the mean gauge pressure p_bar (the co-contraction,
mapped to the controller's output: sigma = 2 (p0 + p_bar), or the stiffness S that p_bar gives at
rest at the run's starting angle), an optional step of the link's mass and inertia the controller
is not told about, and the window its figures are taken over. ``simulate`` runs a list of them
as one batch (one plant per run), starting each on its reference with the pressures of the flat
parametrisation, sampling the controller every step and holding its voltages for the step.

The controller is any callable ``(state, theta_dd, theta_ref, y2_ref, params, joint) -> (u1, u2)``
(``baselines.antagonist.AntagonistFlatness`` is one); ``theta_dd`` is the plant's own angular
acceleration (zero in stick) and ``params``/``joint`` the plant's current parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pma_gym.model import antagonist as ant
from pma_gym.params import PMAParams
from pma_gym.references import Constant, Reference, Sinusoid, SmoothStep, Sum

BAR = 1e5  # Pa


@dataclass(frozen=True)
class Run:
    """One reference run: angle and mean-pressure references, an unannounced link-mass step, a window."""

    name: str
    duration: float
    theta: Reference
    p_bar: Reference  # mean gauge pressure (p1 + p2)/2 - p0, Pa
    window: float = 0.0  # figures over [window, duration]
    mass_time: float = math.inf  # when the link's m and J are multiplied by mass_factor, s
    mass_factor: float = 1.0


def step_run(duration_s: float = 0.5, name: str = "step", total: float = 2.0) -> Run:
    """theta 0 -> 0.8 rad as a C^3 smooth step at 0.25 s over ``duration_s``, p_bar 0.8 bar g (J24)."""
    return Run(name, total, SmoothStep(0.0, 0.8, 0.25, duration_s), Constant(0.8 * BAR))


def sine_run(frequency: float = 0.5, p_bar: float = 0.8, name: str = "sine") -> Run:
    """theta_d = -0.5 cos(2 pi f t) at p_bar [bar g] held, 5 s, figures from 1 s."""
    return Run(name, 5.0, Sinusoid(0.0, 0.5, 2 * math.pi * frequency, -math.pi / 2), Constant(p_bar * BAR),
               window=1.0)


def spec_runs() -> dict[str, Run]:
    """The four reference runs and the limit scan's steps and sines (docs/model.md 11.6)."""
    cocon = Sum((Constant(0.4 * BAR), SmoothStep(0.0, 1.0 * BAR, 0.5, 0.3),
                 SmoothStep(0.0, -1.0 * BAR, 2.0, 0.3)))
    return {
        "step": step_run(),
        "sine": sine_run(),
        "cocon": Run("cocon", 3.0, Constant(0.5), cocon),
        "mass": Run("mass", 3.0, Constant(0.8), Constant(0.8 * BAR), window=1.5, mass_time=0.5,
                    mass_factor=1.3),
        "step 0.25 s": step_run(0.25, "step 0.25 s"),
        "step 0.15 s": step_run(0.15, "step 0.15 s"),
        "step 0.10 s": step_run(0.10, "step 0.10 s"),
        **{f"sine {f} Hz": sine_run(f, name=f"sine {f} Hz") for f in (1, 2, 3)},
        **{f"sine at {pb} bar": sine_run(0.5, pb, f"sine at {pb} bar") for pb in (0.2, 1.6)},
    }


@dataclass
class Trace:
    """The recorded batch: arrays of shape (steps + 1, runs) (voltages: (steps, runs))."""

    runs: list[Run]
    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    theta_ref: np.ndarray
    y2: np.ndarray
    y2_ref: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    slack: np.ndarray  # a tendon slack (its pull clamped at zero)
    pull: np.ndarray  # the smaller of the two pulls, N
    stiffness: np.ndarray  # S (J11), N m/rad

    def window(self, i: int) -> np.ndarray:
        """Mask of the samples inside run i's window."""
        run = self.runs[i]
        return (self.t >= run.window - 1e-12) & (self.t <= run.duration + 1e-12)


def references(runs: list[Run], t: np.ndarray, params: PMAParams, joint: ant.AntagonistParams,
               output: str) -> tuple[tuple, tuple]:
    """The angle references (theta_d, theta_d', theta_d'', theta_d''') and the co-contraction
    references (y2_d, y2_d') of every run at every time, each of shape (len(t), runs)."""
    theta = tuple(np.stack(x, axis=-1) for x in zip(*(r.theta(t) for r in runs), strict=True))
    pb, pb1, _, _ = (np.stack(x, axis=-1) for x in zip(*(r.p_bar(t) for r in runs), strict=True))
    sigma, sigma1 = 2.0 * (params.p0 + pb), 2.0 * pb1
    if output == "sigma":
        return theta, (sigma, sigma1)
    s, slope = ant.stiffness_for_sigma(theta[0][0], sigma, params, joint)  # at each run's first angle
    return theta, (s, slope * sigma1)


def simulate(runs: list[Run], controller: Callable, params: PMAParams | None = None,
             joint: ant.AntagonistParams | None = None, output: str = "sigma", valve: str = "physical",
             friction: str = "viscous", dt: float = 1e-3, substeps: int = 1) -> Trace:
    """Run every ``Run`` as one plant of a batch under ``controller`` for the longest duration.

    ``output`` names the co-contraction output the controller tracks (its reference is built
    here); the plant always uses ``valve`` and ``friction`` as given.
    """
    params = params or PMAParams()
    joint = joint or ant.AntagonistParams()
    steps = int(round(max(r.duration for r in runs) / dt))
    t = np.arange(steps + 1) * dt
    theta_ref, y2_ref = references(runs, t, params, joint, output)
    theta, omega = theta_ref[0][0], theta_ref[1][0]
    p1, p2 = ant.flat_pressures(theta, omega, theta_ref[2][0], y2_ref[0][0], params, joint, output)
    mass_time = np.array([r.mass_time for r in runs], dtype=float)
    mass_factor = np.array([r.mass_factor for r in runs], dtype=float)
    factor, plant_joint = np.ones(len(runs)), joint
    states, volts = [(theta, omega, p1, p2)], []
    for k in range(steps):
        now = np.where(t[k] >= mass_time - 1e-12, mass_factor, 1.0)
        if not np.array_equal(now, factor):  # the unannounced step of the link: a new plant joint
            factor = now
            plant_joint = joint.with_changes(m=joint.m * factor, J=joint.J * factor)
        acc = ant.plant_acceleration(theta, omega, p1, p2, params, plant_joint, friction)
        u1, u2 = controller((theta, omega, p1, p2), acc, tuple(x[k] for x in theta_ref),
                            tuple(x[k] for x in y2_ref), params, plant_joint)
        volts.append((u1, u2))
        theta, omega, p1, p2 = ant.step(theta, omega, p1, p2, u1, u2, params, plant_joint, valve, friction,
                                        dt, substeps)
        states.append((theta, omega, p1, p2))
    theta, omega, p1, p2 = (np.array(x) for x in zip(*states, strict=True))
    u1, u2 = (np.array(x) for x in zip(*volts, strict=True))
    t1, t2, s1, s2 = ant.tendon_pulls(p1, p2, theta, params, joint)
    y2 = ant.co_contraction(theta, p1, p2, params, joint, output)
    stiff = ant.pressure_stiffness(theta, p1, p2, params, joint)
    return Trace(list(runs), t, theta, omega, p1, p2, theta_ref[0], y2, y2_ref[0], u1, u2, s1 | s2,
                 np.minimum(t1, t2), stiff)


def figures(trace: Trace, i: int, params: PMAParams | None = None, u_max: float = 5.0) -> dict[str, Any]:
    """Run i's figures: the angle error rms/max/final [mrad] and the largest co-contraction error
    [% of y2_d] over its window; over the whole run the pressure ranges [bar g], the voltage
    ranges [V], the steps with a saturated valve [%], the steps with a slack tendon, the smallest
    pull [N], the ranges of S [N m/rad] and of the mean gauge pressure [bar g] and the peak angle
    error [mrad]."""
    w, run = trace.window(i), trace.t <= trace.runs[i].duration + 1e-12
    err = (trace.theta[:, i] - trace.theta_ref[:, i]) * 1e3
    u1, u2 = trace.u1[run[1:], i], trace.u2[run[1:], i]
    p0 = (params or PMAParams()).p0
    y2e = np.abs(trace.y2[w, i] - trace.y2_ref[w, i]) / np.abs(trace.y2_ref[w, i])
    sat = (np.abs(u1) >= u_max - 1e-9) | (np.abs(u2) >= u_max - 1e-9)

    def bar_range(p: np.ndarray) -> tuple[float, float]:
        return float((p[run, i].min() - p0) / BAR), float((p[run, i].max() - p0) / BAR)

    return {
        "rms": float(np.sqrt(np.mean(err[w] ** 2))), "max": float(np.max(np.abs(err[w]))),
        "final": float(err[w][-1]), "peak": float(np.max(np.abs(err[run]))),
        "p1": bar_range(trace.p1), "p2": bar_range(trace.p2),
        "u1": (float(u1.min()), float(u1.max())), "u2": (float(u2.min()), float(u2.max())),
        "sat": float(100 * np.mean(sat)), "y2_err": float(100 * y2e.max()),
        "slack": int(np.sum(trace.slack[run, i])), "pull": float(trace.pull[run, i].min()),
        "S": (float(trace.stiffness[run, i].min()), float(trace.stiffness[run, i].max())),
        "p_bar": bar_range((trace.p1 + trace.p2) / 2),
    }
