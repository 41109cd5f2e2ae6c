"""Excitation signals for a rig, and the simulated stand-in for the rig that records them.

The thesis plant is open-loop unstable (one pole near +12 1/s at rest, docs/model.md 1.6): a voltage
signal alone drives the load to the end of its range within a fraction of a second. So the
excitation is a voltage *added* to a stabilising feedback, and what is recorded and fitted is
the voltage actually applied (feedback + excitation). ``record`` simulates that loop with the
model's own physics; ``read_sensors`` then reads it through the envs' sensor models.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from pma_gym.envs.backend import select_backend
from pma_gym.model.plant import Plant
from pma_gym.model.sensors import Sensors
from pma_gym.params import PMAParams
from pma_gym.plants import plant_kind
from pma_gym.sysid.simulate import _stepper, param_table

KINDS = ("prbs", "chirp", "steps", "random-steps")


def _check(amplitude: float, duration: float, dt: float) -> int:
    for name, v in (("amplitude", amplitude), ("duration", duration), ("dt", dt)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} must be a finite number > 0")
    n = int(round(duration / dt))
    if n < 2:
        raise ValueError(f"duration = {duration!r} s with dt = {dt!r} s gives {n} samples; at least 2 needed")
    return n


def prbs(amplitude: float, duration: float, dt: float, seed: int = 0, hold: float = 0.1) -> np.ndarray:
    """Pseudo-random binary sequence: +-amplitude [V], each level held a random 1..3 x ``hold`` s."""
    n = _check(amplitude, duration, dt)
    rng = np.random.default_rng(seed)
    out = np.empty(n)
    k, level = 0, amplitude * rng.choice((-1.0, 1.0))
    while k < n:
        m = max(1, int(round(hold * rng.integers(1, 4) / dt)))
        out[k:k + m] = level
        k, level = k + m, -level
    return out


def chirp(amplitude: float, duration: float, dt: float, seed: int = 0, f0: float = 0.2,
          f1: float = 10.0) -> np.ndarray:
    """Linear sine sweep from ``f0`` to ``f1`` Hz, amplitude [V] (``seed`` picks the start phase)."""
    n = _check(amplitude, duration, dt)
    t = np.arange(n) * dt
    phase = np.random.default_rng(seed).uniform(0, 360)
    return amplitude * scipy.signal.chirp(t, f0, t[-1], f1, phi=phase)


def steps(amplitude: float, duration: float, dt: float, seed: int = 0, hold: float = 0.25) -> np.ndarray:
    """Random steps: levels uniform in [-amplitude, amplitude] V, each held ``hold`` s."""
    n = _check(amplitude, duration, dt)
    m = max(1, int(round(hold / dt)))
    levels = np.random.default_rng(seed).uniform(-amplitude, amplitude, n // m + 1)
    return np.repeat(levels, m)[:n]


def random_steps(amplitude: float, duration: float, dt: float, seed: int = 0,
                 hold: tuple[float, float] = (0.1, 0.4)) -> np.ndarray:
    """Random steps held a random time each: levels uniform in [-amplitude, amplitude] V, holds
    uniform in ``hold`` s. Short holds add stick entries and breakaways (what the Karnopp
    thresholds act on), long ones let the load settle."""
    n = _check(amplitude, duration, dt)
    try:
        lo, hi = (float(v) for v in hold)
        ok = np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi
    except (TypeError, ValueError):  # not a pair of numbers
        ok = False
    if not ok:
        raise ValueError(f"hold = {hold!r} must be a (low, high) pair of seconds, 0 < low <= high")
    rng = np.random.default_rng(seed)
    out, k = np.empty(n), 0
    while k < n:
        m = max(1, int(round(rng.uniform(lo, hi) / dt)))
        out[k:k + m] = rng.uniform(-amplitude, amplitude)
        k += m
    return out


SIGNALS = {"prbs": prbs, "chirp": chirp, "steps": steps, "random-steps": random_steps}


def excitation(kind: str, amplitude: float, duration: float, dt: float, seed: int = 0) -> np.ndarray:
    """The excitation voltage of ``kind`` (one of ``KINDS``), one value per sample."""
    if kind not in SIGNALS:
        raise ValueError(f"excitation kind {kind!r}; valid kinds are {list(SIGNALS)}")
    return SIGNALS[kind](amplitude, duration, dt, seed)


@dataclass(frozen=True)
class Feedback:
    """Stabilising state feedback u = u_exc - k_p*(p - p_set) - k_z*(z - z_set) - k_v*zdot [V].

    ``gains`` is (k_p [V/Pa], k_z [V/m], k_v [V s/m]); ``stabilising_feedback`` places the
    poles of the linearised slip dynamics.
    """

    z_set: float
    p_set: float
    gains: tuple[float, float, float]

    def voltage(self, u_exc, p, z, zdot):
        kp, kz, kv = self.gains
        return u_exc - kp * (p - self.p_set) - kz * (z - self.z_set) - kv * zdot


def stabilising_feedback(plant: str, params: PMAParams, z_set: float = 0.065,
                         poles: tuple[float, float, float] = (-30.0, -35.0, -40.0)) -> Feedback:
    """State feedback placing the poles of the plant linearised at rest at ``z_set`` (slip mode)."""
    model = Plant(load=plant_kind(plant).load, friction="viscous")
    p_set = float(model.equilibrium_pressure(z_set, params))
    x = np.array([p_set, z_set, 0.0])

    def f(x, u):
        return np.array(model.derivative(x[0], x[1], x[2], u, params), dtype=float)

    a = np.zeros((3, 3))
    for j, eps in enumerate((1.0, 1e-7, 1e-7)):
        d = np.zeros(3)
        d[j] = eps
        a[:, j] = (f(x + d, 0.0) - f(x - d, 0.0)) / (2 * eps)
    b = ((f(x, 1e-3) - f(x, -1e-3)) / 2e-3)[:, None]
    k = scipy.signal.place_poles(a, b, poles).gain_matrix[0]
    return Feedback(z_set, p_set, (float(k[0]), float(k[1]), float(k[2])))


def record(plant: str, u_exc: np.ndarray, params: PMAParams, dt: float, feedback: Feedback | None = None,
           u_max: float = 5.0, backend: str = "auto") -> dict[str, np.ndarray]:
    """Simulate the rig: excitation + feedback on the true state, from rest at ``feedback.z_set``.

    ``feedback`` (default: ``stabilising_feedback`` designed on Table 4.1, as a user would tune it
    before knowing the rig) keeps its gains; its set pressure is the rig's own equilibrium
    pressure at ``z_set`` (what an integral action on a real rig settles to).

    Returns noise-free columns ``t, u, p, z`` (``alpha`` too for the joint), ``u`` the applied
    (clipped) voltage. ``t[k]`` is the time of the state after ``k`` steps; ``u[k]`` acts from
    ``t[k]`` to ``t[k+1]`` (the last one is the excitation's last value, never applied).
    """

    feedback = feedback or stabilising_feedback(plant, PMAParams())
    kind = plant_kind(plant)
    p_eq = float(Plant(load=kind.load).equilibrium_pressure(feedback.z_set, params))
    feedback = Feedback(feedback.z_set, p_eq, feedback.gains)
    step = _stepper(plant, select_backend(backend))
    table = param_table([params])
    n = len(u_exc)
    p, z, v = (np.array([x]) for x in (feedback.p_set, feedback.z_set, 0.0))
    karnopp = np.ones(1, dtype=bool)
    out = {k: np.empty(n) for k in ("t", "u", "p", "z")}
    for k in range(n):
        u = np.clip(feedback.voltage(u_exc[k], p, z, v), -u_max, u_max)
        out["t"][k], out["u"][k], out["p"][k], out["z"][k] = k * dt, u[0], p[0], z[0]
        if k + 1 < n:
            step(p, z, v, u, table, dt, 1, karnopp)
    if not np.all(np.isfinite(out["z"])) or np.any(out["z"] <= params.z_min) or np.any(
            out["z"] >= kind.upper_edge(params)):
        raise ValueError("the simulated rig left the working range; lower the excitation amplitude")
    if not kind.output_is_length:
        out[kind.output_key] = kind.output(out["z"], params)
    return out


def _check_sigma(sigma: dict[str, float]) -> None:
    bad = [k for k, v in sigma.items() if not (np.isfinite(v) and v > 0)]
    if bad:
        raise ValueError(f"sigma {sigma!r}: every noise std must be a finite number > 0 (not {bad})")


def separation(plant: str, u_exc: np.ndarray, params: PMAParams, changes: dict[str, float],
               sigma: dict[str, float], dt: float, feedback: Feedback | None = None) -> float:
    """How well a recording of ``u_exc`` can tell ``params`` from ``params.with_changes(**changes)``.

    The best any estimator can do, for one that knows everything but ``changes``: the squared
    difference of the two noise-free recordings (``record``) in noise variances, summed over the
    columns of ``sigma`` (column -> noise std, e.g. ``{"p": 200.0, "z": 1e-5}``). With white noise
    this is the log-likelihood ratio's scale: below 3.84 (chi-square, one degree of freedom, 95 %)
    both sets lie inside one 95 % likelihood-ratio interval, so the recording cannot separate them.
    """
    _check_sigma(sigma)  # before the two simulations
    base = record(plant, u_exc, params, dt, feedback)
    return noise_distance(base, record(plant, u_exc, params.with_changes(**changes), dt, feedback), sigma)


def noise_distance(a: dict[str, np.ndarray], b: dict[str, np.ndarray], sigma: dict[str, float]) -> float:
    """sum over the columns of ``sigma`` of ((b - a) / std)^2: two recordings' (``record``) squared
    difference in noise variances (``separation``, for one recording compared with several)."""
    _check_sigma(sigma)
    missing = [k for k in sigma if k not in a or k not in b]
    if missing:
        plant = "joint" if "alpha" in a else "length"  # record() adds alpha for the joint only
        raise ValueError(f"sigma names columns {missing}; a {plant} recording has {sorted(set(a) & set(b))}")
    return float(sum(np.sum(((b[k] - a[k]) / s) ** 2) for k, s in sigma.items()))


def read_sensors(columns: dict[str, np.ndarray], sensors: Sensors,
                 rng: np.random.Generator) -> dict[str, np.ndarray]:
    """The recorded columns as the rig's ``sensors`` read them (``pma_gym.model.sensors``, the
    model the envs use): the pressure ``p`` and the output (``z``, or ``alpha`` for the joint)
    get its noise, offset, ADC steps and delay; ``t`` and ``u`` stay as they are.
    """
    out = dict(columns)
    key = "alpha" if "alpha" in columns else "z"
    p, y = np.asarray(columns["p"], dtype=float), np.asarray(columns[key], dtype=float)
    sensors = sensors.fresh()
    if sensors.delay:  # at rest before t = 0 (Sensors.reset): the first readings are of the start state
        sensors.reset(1, (p[:1], y[:1]))
        read = [sensors.measure(p[k:k + 1], y[k:k + 1], rng) for k in range(len(p))]
        out["p"], out[key] = (np.concatenate(v) for v in zip(*read, strict=True))
    else:
        out["p"], out[key] = sensors.read(p, y, rng)
    return out
