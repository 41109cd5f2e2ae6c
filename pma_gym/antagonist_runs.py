"""Reference runs of the antagonistic joint under a controller (docs/model.md 11.6).

A ``Run`` is a reference for the angle, one for the mean gauge pressure p_bar (the co-contraction,
mapped to the controller's output: sigma = 2 (p0 + p_bar), or the stiffness S that p_bar gives at
rest at the run's starting angle), the plant's parameters at the start and their steps (supply
pressure, temperature, link mass, friction thresholds: the controller is not told), its joint
friction law and the window its figures are taken over. ``simulate`` runs a list of them as one
batch (one plant per run), starting each on its reference with the pressures of the flat
parametrisation, sampling the controller every step and holding its voltages for the step. A run
whose state leaves the muscles' working range (or is not finite) ends early: its state is held
from then on and the time is recorded.

The controller is any callable ``(state, theta_dd, theta_ref, y2_ref, params, joint) -> (u1, u2)``
(``baselines.antagonist.AntagonistFlatness`` is one); ``theta_dd`` is the plant's own angular
acceleration (zero in stick) and ``params``/``joint`` the plant's current parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from pma_gym.model import antagonist as ant
from pma_gym.params import PMAParams
from pma_gym.references import Constant, Reference, Sinusoid, SmoothStep, Sum

BAR = 1e5  # Pa
PARAM_FIELDS = tuple(f.name for f in fields(PMAParams) if f.init)
JOINT_FIELDS = ant.JOINT_FIELDS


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
    params: Mapping[str, float] = field(default_factory=dict)  # PMAParams/AntagonistParams fields at t = 0
    steps: tuple[tuple[float, Mapping[str, float]], ...] = ()  # (time [s], fields set from then on)
    friction: str = "viscous"  # the joint's friction law, ant.JOINT_FRICTIONS
    description: str = ""

    def __post_init__(self) -> None:
        if self.friction not in ant.JOINT_FRICTIONS:
            raise ValueError(f"Run {self.name!r}: friction = {self.friction!r} is not allowed; "
                             f"valid values are {list(ant.JOINT_FRICTIONS)}")
        for changes in (self.params, *(c for _, c in self.steps)):
            bad = sorted(set(changes) - set(PARAM_FIELDS) - set(JOINT_FIELDS))
            if bad:
                raise ValueError(f"Run {self.name!r} sets unknown parameter(s) {bad}; valid names are "
                                 f"{sorted(PARAM_FIELDS + JOINT_FIELDS)}")
        times = [t for t, _ in self.steps]
        if times != sorted(times) or any(not (0.0 <= t < math.inf) for t in times):
            raise ValueError(f"Run {self.name!r}: step times {times} must be finite, >= 0 and in order")

    def changes_at(self, t: float) -> dict[str, float]:
        """The parameter fields this run sets at time t (its start values, then its steps)."""
        out = dict(self.params)
        for when, changes in self.steps:
            if t >= when - 1e-12:
                out.update(changes)
        return out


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
    end: np.ndarray = None  # (runs,) time of each run's early end, s (inf: none)

    def window(self, i: int) -> np.ndarray:
        """Mask of the samples inside run i's window."""
        run = self.runs[i]
        end = math.inf if self.end is None else self.end[i]
        return (self.t >= run.window - 1e-12) & (self.t <= min(run.duration, end) + 1e-12)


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


def plant_parameters(runs: list[Run], t: float | np.ndarray, params: PMAParams, joint: ant.AntagonistParams,
                     friction: str | None = None,
                     mixed: bool | None = None) -> tuple[PMAParams, ant.AntagonistParams]:
    """The plant's parameters of every run at time t (one time, or one per run), as arrays over
    the runs where they differ.

    The runs' own settings and steps replace the fields of ``params``/``joint``; a mass step
    (``mass_time``) then scales m and J. Under a batch that mixes friction laws (``friction``
    None: each run's own), the viscous runs get zero Karnopp thresholds, which never stick;
    ``mixed`` says whether the batch mixes them when ``runs`` is only part of it (None: judged
    from ``runs``).
    """
    n = len(runs)
    times = np.broadcast_to(np.asarray(t, dtype=float), (n,))
    changes = [r.changes_at(float(ti)) for r, ti in zip(runs, times, strict=True)]

    def column(base: object, name: str) -> dict[str, np.ndarray]:
        if not any(name in c for c in changes):
            return {}
        default = np.broadcast_to(np.asarray(getattr(base, name), dtype=float), (n,))
        return {name: np.array([c.get(name, default[i]) for i, c in enumerate(changes)], dtype=float)}

    par = {k: v for name in PARAM_FIELDS for k, v in column(params, name).items()}
    jnt = {k: v for name in JOINT_FIELDS for k, v in column(joint, name).items()}
    factor = np.array([r.mass_factor if ti >= r.mass_time - 1e-12 else 1.0
                       for r, ti in zip(runs, times, strict=True)])
    if np.any(factor != 1.0):
        jnt["m"] = jnt.get("m", joint.m) * factor
        jnt["J"] = jnt.get("J", joint.J) * factor
    if friction is None and (len({r.friction for r in runs}) > 1 if mixed is None else mixed):
        viscous = np.array([r.friction == "viscous" for r in runs])
        for name in ("omega_thr", "tau_thr"):
            jnt[name] = np.where(viscous, 0.0, jnt.get(name, getattr(joint, name)))
    return (params.with_changes(**par) if par else params), (joint.with_changes(**jnt) if jnt else joint)


def _active(runs: list[Run], t: float) -> tuple:
    """Which of each run's steps have happened by time t: the plant changes when this does."""
    return tuple((sum(t >= w - 1e-12 for w, _ in r.steps), t >= r.mass_time - 1e-12) for r in runs)


#: why a run ended early, by the code ``end_code`` gives (1 + the index)
REASONS = ("angle_range", "pressure_range", "non_finite")


def batch_friction(runs: list[Run], friction: str | None) -> str:
    """The friction law of a batch: ``friction`` where given, else Karnopp if any run has it."""
    if friction is not None:
        return friction
    return "karnopp" if any(r.friction == "karnopp" for r in runs) else "viscous"


def end_code(theta: Any, omega: Any, p1: Any, p2: Any, params: PMAParams, joint: ant.AntagonistParams) -> Any:
    """0 inside, else 1 + the index of the reason in ``REASONS``: a non-finite state first, then an
    angle off the muscles' branch, then a pressure not above zero (an early end)."""
    lo, hi = ant.angle_range(params, joint)
    finite = np.isfinite(theta) & np.isfinite(omega) & np.isfinite(p1) & np.isfinite(p2)
    outside = (theta < lo) | (theta > hi)
    code = np.where(~(p1 > 0) | ~(p2 > 0), 2, 0)
    code = np.where(outside, 1, code)
    return np.where(~finite, 3, code)


def simulate(runs: list[Run], controller: Callable, params: PMAParams | None = None,
             joint: ant.AntagonistParams | None = None, output: str = "sigma", valve: str = "physical",
             friction: str | None = None, dt: float = 1e-3, substeps: int = 1) -> Trace:
    """Run every ``Run`` as one plant of a batch under ``controller`` for the longest duration.

    ``output`` names the co-contraction output the controller tracks (its reference is built
    here); the plant uses ``valve``, and ``friction`` for every run (None: each run's own law).
    ``params``/``joint`` are the plant's parameters before each run's own settings.
    """
    params = params or PMAParams()
    joint = joint or ant.AntagonistParams()
    law = batch_friction(runs, friction)
    steps = int(round(max(r.duration for r in runs) / dt))
    t = np.arange(steps + 1) * dt
    plant_params, plant_joint = plant_parameters(runs, 0.0, params, joint, friction)
    theta_ref, y2_ref = references(runs, t, plant_params, plant_joint, output)
    theta, omega = theta_ref[0][0], theta_ref[1][0]
    p1, p2 = ant.flat_pressures(theta, omega, theta_ref[2][0], y2_ref[0][0], plant_params, plant_joint,
                                output)
    key = _active(runs, 0.0)
    end = np.full(len(runs), math.inf)
    states, volts = [(theta, omega, p1, p2)], []
    for k in range(steps):
        if _active(runs, t[k]) != key:  # a step of the plant's parameters, unknown to the controller
            key = _active(runs, t[k])
            plant_params, plant_joint = plant_parameters(runs, t[k], params, joint, friction)
        acc = ant.plant_acceleration(theta, omega, p1, p2, plant_params, plant_joint, law)
        u1, u2 = controller((theta, omega, p1, p2), acc, tuple(x[k] for x in theta_ref),
                            tuple(x[k] for x in y2_ref), plant_params, plant_joint)
        ended = np.isfinite(end)
        u1, u2 = np.where(ended, 0.0, u1), np.where(ended, 0.0, u2)
        volts.append((u1, u2))
        new = ant.step(theta, omega, p1, p2, u1, u2, plant_params, plant_joint, valve, law, dt, substeps)
        out = (end_code(*new, plant_params, plant_joint) > 0) & ~ended
        end = np.where(out, t[k + 1], end)
        hold = np.isfinite(end)  # an ended run keeps its last state inside the range
        theta, omega, p1, p2 = (np.where(hold, old, x)
                                for old, x in zip((theta, omega, p1, p2), new, strict=True))
        states.append((theta, omega, p1, p2))
    theta, omega, p1, p2 = (np.array(x) for x in zip(*states, strict=True))
    u1, u2 = (np.array(x) for x in zip(*volts, strict=True))
    t1, t2, s1, s2 = ant.tendon_pulls(p1, p2, theta, params, joint)
    y2 = ant.co_contraction(theta, p1, p2, params, joint, output)
    stiff = ant.pressure_stiffness(theta, p1, p2, params, joint)
    return Trace(list(runs), t, theta, omega, p1, p2, theta_ref[0], y2, y2_ref[0], u1, u2, s1 | s2,
                 np.minimum(t1, t2), stiff, end)


def figures(trace: Trace, i: int, params: PMAParams | None = None, u_max: float = 5.0) -> dict[str, Any]:
    """Run i's figures: the angle error rms/max/final [mrad] and the largest co-contraction error
    [% of y2_d] over its window; over the whole run the pressure ranges [bar g], the voltage
    ranges [V], the steps with a saturated valve [%], the steps with a slack tendon, the smallest
    pull [N], the ranges of S [N m/rad] and of the mean gauge pressure [bar g], the peak angle
    error [mrad], the total variation of each voltage [V] and the time of an early end [s] (inf:
    none; every figure stops there)."""
    end = math.inf if trace.end is None else trace.end[i]
    w, run = trace.window(i), trace.t <= min(trace.runs[i].duration, end) + 1e-12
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
        "tv_u1": float(np.sum(np.abs(np.diff(u1)))), "tv_u2": float(np.sum(np.abs(np.diff(u2)))),
        "y2_rms": float(100 * np.sqrt(np.mean(y2e**2))),
        "end": math.inf if trace.end is None else float(trace.end[i]),
    }
