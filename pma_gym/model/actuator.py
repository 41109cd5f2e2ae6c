"""Valve dynamics between the commanded and the effective voltage: dead time, lag, deadband.

The commanded voltage u_k is held over the control step [t_k, t_k + dt). The valve answers

    1. dead time: the command of step k - d acts at step k (d whole samples; a ring buffer);
    2. first-order lag of the spool, x' = w (u - x), w = 2 pi f_c (bandwidth f_c in Hz);
    3. deadband of the spool overlap: U = sign(x) * max(|x| - u_db, 0).

The lag is discretised exactly for a held input: over one step x(t_k + s) = u + (x_k - u) e^{-w s},
so x_{k+1} = u + (x_k - u) a with a = e^{-w dt}. The plant gets one voltage per step (its
integrator holds it), the step's mean of the spool position,

    x_mean = u + (x_k - u) (1 - a) / (w dt),

which delivers the exact charge through a valve linear in U (the thesis valve at a given p).
The deadband acts on that mean. f_c = inf (no lag) gives x = u; all three off (``ideal``)
return the command itself, bit for bit.

``"realistic"`` (``ACTUATORS``): a Festo MPYE-5-1/8 proportional directional valve driving the
muscle through 1 m of tubing, at a 1 kHz control step:

* bandwidth 100 Hz: the MPYE-5-1/8's critical (cut-off) frequency in its data sheet
  (65 ... 125 Hz across the sizes M5 ... 3/8);
* deadband 0.1 V: the data sheet's tolerance of the mid-position, 5 V +- 0.1 V, of its 0 ... 10 V
  input, which is U = -5 ... 5 V here; a command inside it may leave the spool closed;
* dead time 3 ms: a pressure wave needs l / c = 1 m / 346 m/s = 2.9 ms (c = sqrt(eta R T) at
  298 K) from the valve to the muscle, rounded to whole samples.

The MPYE figures are quoted from its data sheet as commonly cited, not re-read in writing this.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pma_gym.validation import is_number, resolve

#: pressure-wave travel time through 1 m of tubing, l / sqrt(eta R T) at 298 K, s
TUBE_DELAY = 1.0 / math.sqrt(1.4 * 287.0 * 298.0)


def lag_factor(bandwidth: float, dt: float) -> float:
    """a = exp(-2 pi f_c dt): the held-input lag's decay over one step (0 for f_c = inf)."""
    return 0.0 if math.isinf(bandwidth) else math.exp(-2.0 * math.pi * bandwidth * dt)


def lag_mean_weight(bandwidth: float, dt: float) -> float:
    """(1 - a) / (w dt): weight of (x_k - u) in the step's mean spool position (0 for f_c = inf)."""
    if math.isinf(bandwidth):
        return 0.0
    wdt = 2.0 * math.pi * bandwidth * dt
    return -math.expm1(-wdt) / wdt


def lag_step(u: Any, x: Any, a: Any, w: Any) -> tuple[Any, Any]:
    """(the step's mean spool position, the position at its end) for the held command u from x,
    with ``lag_factor`` a and ``lag_mean_weight`` w (numbers or one per plant)."""
    return u + (x - u) * w, u + (x - u) * a


def deadband(u: Any, width: float) -> Any:
    """U = sign(u) * max(|u| - width, 0): no flow inside +-width, continuous outside, V."""
    return np.sign(u) * np.maximum(np.abs(u) - width, 0.0)


def dead_time_samples(dead_time: Any, dt: float) -> int:
    """The dead time as whole samples: an integer >= 0, or seconds that are a multiple of ``dt``."""
    if not is_number(dead_time):
        raise ValueError(f"dead_time = {dead_time!r} is not allowed; it must be an integer >= 0 (samples) "
                         "or seconds given as a float that is a whole multiple of dt")
    if isinstance(dead_time, (int, np.integer)):
        if dead_time < 0:
            raise ValueError(f"dead_time = {dead_time!r} samples is not allowed; it must be >= 0")
        return int(dead_time)
    k = dead_time / dt
    if not (math.isfinite(k) and k >= 0 and abs(k - round(k)) <= 1e-9 * max(1.0, k)):
        raise ValueError(f"dead_time = {dead_time!r} s is not allowed; it must be >= 0 and a whole "
                         f"multiple of dt = {dt!r} s")
    return int(round(k))


@dataclass(frozen=True)
class Actuator:
    """Dead time, first-order lag and deadband of the valve (module docstring).

    Args:
        bandwidth: the lag's cut-off frequency f_c, Hz, > 0; ``math.inf``: no lag.
        dead_time: whole samples (int >= 0) or seconds (float, a multiple of ``dt``).
        deadband: half width of the dead band around 0 V, V, >= 0.
        dt: the control step, s (the env's ``dt``).

    The state (spool position, dead-time buffer) is per plant and lives in the object: give
    every env its own (``fresh()``). Bad values raise ``ValueError`` naming the value.
    """

    bandwidth: float = math.inf
    dead_time: Any = 0
    deadband: float = 0.0
    dt: float = 1e-3
    _state: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        dt = self.dt
        if not (is_number(dt) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"Actuator.dt = {dt!r} is not allowed; it must be a positive finite number (s)")
        bw = self.bandwidth
        if not (is_number(bw) and bw > 0):
            raise ValueError(f"Actuator.bandwidth = {bw!r} Hz is not allowed; it must be > 0 (inf: no lag)")
        db = self.deadband
        if not (is_number(db) and math.isfinite(db) and db >= 0):
            raise ValueError(f"Actuator.deadband = {db!r} V is not allowed; it must be a finite number >= 0")
        object.__setattr__(self, "bandwidth", float(bw))
        object.__setattr__(self, "deadband", float(db))
        object.__setattr__(self, "dt", float(dt))
        self._state["delay"] = dead_time_samples(self.dead_time, self.dt)
        self._state["a"] = lag_factor(self.bandwidth, self.dt)
        self._state["w"] = lag_mean_weight(self.bandwidth, self.dt)

    @classmethod
    def ideal(cls, dt: float = 1e-3) -> Actuator:
        """No dead time, no lag, no deadband: the effective voltage is the command (the thesis)."""
        return cls(dt=dt)

    @classmethod
    def realistic(cls, dt: float = 1e-3) -> Actuator:
        """The MPYE valve of the module docstring: 100 Hz, 3 ms dead time, 0.1 V deadband."""
        return cls(bandwidth=100.0, dead_time=round(TUBE_DELAY / dt), deadband=0.1, dt=dt)

    def fresh(self) -> Actuator:
        """An unstarted copy with the same settings (its own state)."""
        return Actuator(self.bandwidth, self.dead_time, self.deadband, self.dt)

    @property
    def delay(self) -> int:
        """The dead time in samples."""
        return self._state["delay"]

    @property
    def is_ideal(self) -> bool:
        """True where ``apply`` returns the command unchanged."""
        return math.isinf(self.bandwidth) and self.delay == 0 and self.deadband == 0.0

    def reset(self, n: int, u0: Any = 0.0, mask: Any = None) -> None:
        """Start N plants (or those where ``mask`` is true) at rest: spool and buffer at ``u0``, V."""
        u0 = np.broadcast_to(np.asarray(u0, dtype=float), (n,))
        st = self._state
        if mask is None or st.get("n") != n:
            if mask is not None:
                raise ValueError("Actuator.reset with a mask needs an earlier reset of the same N plants")
            st.update(n=n, x=u0.copy(), buf=np.empty((self.delay, n)), head=0)
            st["buf"][:] = u0
        else:
            m = np.asarray(mask, dtype=bool)
            st["x"][m] = u0[m]
            st["buf"][:, m] = u0[m]

    def apply(self, u: Any) -> Any:
        """The effective voltage of this step for the commands ``u`` of N plants, V (advances the state)."""
        if self.is_ideal:
            return u
        st = self._state
        u = np.asarray(u, dtype=float)
        if st.get("n") is None or st["x"].shape != u.shape:
            raise ValueError(f"Actuator.apply: call reset(n) first (commands of shape {u.shape})")
        if self.delay:
            h = st["head"]
            old = st["buf"][h].copy()
            st["buf"][h] = u
            st["head"] = (h + 1) % self.delay
            u = old
        if math.isinf(self.bandwidth):
            mean = u
        else:
            mean, st["x"] = lag_step(u, st["x"], st["a"], st["w"])
        return deadband(mean, self.deadband) if self.deadband else mean


ACTUATORS = {"ideal": Actuator.ideal, "realistic": Actuator.realistic}


def get_actuator(actuator: str | Actuator | None, dt: float = 1e-3) -> Actuator:
    """An ``Actuator`` from a name of ``ACTUATORS`` (for step ``dt``), the object itself or None (ideal)."""
    if actuator is None:
        return Actuator.ideal(dt)
    return resolve(actuator, ACTUATORS, Actuator,
                   "actuator = {value!r}; valid names are {names} (or an Actuator)",
                   make=lambda factory: factory(dt))
