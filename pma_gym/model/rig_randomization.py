"""A realistic rig drawn anew for each episode, so that a trained policy does not fit one rig.

``RigRandomization`` holds the ranges; given as an env's ``sensors`` it draws the sensor figures,
as its ``valve_dynamics`` the valve's (the name ``"randomized"``: the default ranges). At each
reset every plant draws, from its own generator (the env's ``np_random``; a batched env's row
generator), in this order:

* sensors: the pressure and the output noise levels, each the realistic level
  (``Sensors.realistic``) times a factor uniform in ``noise``; the pressure offset, uniform in
  ``pressure_offset``, Pa; the delay, an integer uniform in ``delay`` (both ends included), samples;
* valve: the lag's bandwidth uniform in ``lag_hz``, Hz; the dead time, an integer uniform in
  ``dead_time``, samples; the deadband's half width uniform in ``deadband``, V.

A range of zero width is that value and draws nothing, so with the realistic figures as zero-width
ranges the rig is ``"realistic"`` bit for bit. The ADC steps stay the realistic ones. Drawn figures
then act as ``Sensors`` and ``Actuator`` describe (the same rules, per plant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from pma_gym.model.actuator import ACTUATORS, Actuator, deadband, lag_factor, lag_mean_weight, lag_step
from pma_gym.model.sensors import QUANTITIES, SENSOR_SETS, Sensors, reading
from pma_gym.validation import is_number, resolve

#: the fields that are whole samples; the others are real numbers
_INTEGER = ("delay", "dead_time")
_UNITS = {"noise": "a factor on the realistic level", "pressure_offset": "Pa", "delay": "samples",
          "lag_hz": "Hz", "dead_time": "samples", "deadband": "V"}
#: what the low end must be, as a test and in words (default: >= 0)
_LOW = {"pressure_offset": (lambda lo: True, "low <= high"), "lag_hz": (lambda lo: lo > 0, "0 < low <= high")}


@dataclass(frozen=True)
class RigRandomization:
    """Ranges (low, high) of the rig's figures drawn per episode (module docstring)."""

    noise: tuple = (0.5, 2.0)
    pressure_offset: tuple = (-15e3, 15e3)
    delay: tuple = (1, 3)
    lag_hz: tuple = (50.0, 200.0)
    dead_time: tuple = (2, 4)
    deadband: tuple = (0.05, 0.15)

    def __post_init__(self) -> None:
        for f in fields(self):
            name, rng = f.name, getattr(self, f.name)
            integer = name in _INTEGER
            low_ok, cond = _LOW.get(name, (lambda lo: lo >= 0, "0 <= low <= high"))
            ok = isinstance(rng, (tuple, list)) and len(rng) == 2 and all(
                is_number(v) and math.isfinite(v) and (not integer or float(v).is_integer()) for v in rng)
            if not (ok and low_ok(rng[0]) and rng[0] <= rng[1]):
                kind = "integers" if integer else "finite numbers"
                raise ValueError(f"RigRandomization.{name} = {rng!r} is not allowed; it must be a pair "
                                 f"(low, high) of {kind} with {cond} ({_UNITS[name]})")
            cast = int if integer else float
            object.__setattr__(self, name, (cast(rng[0]), cast(rng[1])))

    def draw(self, name: str, rng: np.random.Generator) -> Any:
        """One value of the range ``name`` from ``rng`` (none drawn where the range has zero width)."""
        lo, hi = getattr(self, name)
        if lo == hi:
            return lo
        return int(rng.integers(lo, hi + 1)) if name in _INTEGER else float(rng.uniform(lo, hi))


class DelayLine:
    """Ring buffers of N plants' past values (``width`` of them per plant), each delayed by its
    own number of samples, at most ``longest``: ``push`` returns the value pushed ``delay[i]``
    pushes ago (the reset value before that)."""

    def __init__(self, width: int, longest: int) -> None:
        self.width, self.size = width, max(longest, 1)
        self.delay = np.zeros(0, dtype=np.int64)
        self.buf = np.zeros((self.size, width, 0))
        self.head = 0

    def fill(self, n: int, rows: np.ndarray, values: np.ndarray) -> None:
        """Plants ``rows`` (of n) hold ``values`` (width, n) in all their past samples."""
        if self.buf.shape[2] != n:
            self.buf, self.head = np.zeros((self.size, self.width, n)), 0
        self.buf[:, :, rows] = values[:, rows]

    def push(self, x: np.ndarray) -> np.ndarray:
        """The delayed values (width, N) for this sample's ``x`` (width, N)."""
        cols = np.arange(x.shape[1])
        old = self.buf[(self.head - self.delay) % self.size, :, cols].T
        self.buf[self.head] = x
        self.head = (self.head + 1) % self.size
        return np.where(self.delay == 0, x, old)


def _figures(n: int, names: tuple, start: dict) -> dict:
    return {name: np.full(n, start.get(name, 0), dtype=np.int64 if name in _INTEGER else float)
            for name in names}


class DrawnSensors:
    """The realistic sensor set with figures drawn per plant and episode (``Sensors``' interface)."""

    is_ideal = False
    provides = QUANTITIES[:2]

    def __init__(self, ranges: RigRandomization, plant: str) -> None:
        self.ranges, self.plant, self.base = ranges, plant, Sensors.realistic(plant)
        self.line = DelayLine(2, ranges.delay[1])
        self.noisy = ranges.noise != (0.0, 0.0)
        self.figures = _figures(0, ("pressure_noise", "length_noise", "pressure_offset", "delay"), {})

    def fresh(self) -> DrawnSensors:
        return DrawnSensors(self.ranges, self.plant)

    def draw(self, n: int, rows: np.ndarray, rngs: Any) -> None:
        """New figures for the plants ``rows`` (of n), each from its generator ``rngs[i]``."""
        f, r, base = self.figures, self.ranges, self.base
        if f["delay"].size != n:
            self.figures = f = _figures(n, tuple(f), vars(base))
        for i in rows:
            g = rngs[i]
            f["pressure_noise"][i] = base.pressure_noise * r.draw("noise", g)
            f["length_noise"][i] = base.length_noise * r.draw("noise", g)
            f["pressure_offset"][i] = r.draw("pressure_offset", g)
            f["delay"][i] = r.draw("delay", g)
        self.line.delay = f["delay"]

    def reset(self, n: int, first_measurement: tuple[Any, Any], mask: Any = None) -> None:
        """As ``Sensors.reset``: the delay buffers of the plants (``mask``) hold their state."""
        rows = np.arange(n) if mask is None else np.flatnonzero(mask)
        self.line.fill(n, rows, np.stack(np.broadcast_arrays(*first_measurement)).astype(float))

    def measure(self, p: Any, y: Any, rng: Any) -> tuple[Any, Any]:
        """As ``Sensors.measure``, each plant with its own figures."""
        p, y = self.line.push(np.stack([np.asarray(p, dtype=float), np.asarray(y, dtype=float)]))
        return self.read(p, y, rng)

    def read(self, p: Any, y: Any, rng: Any, rows: Any = slice(None)) -> tuple[Any, Any]:
        """As ``Sensors.read``, each plant with its own figures (of the plants ``rows``: all)."""
        f, base = self.figures, self.base
        return reading(p, y, rng if self.noisy else None, f["pressure_noise"][rows], f["length_noise"][rows],
                       f["pressure_offset"][rows], base.pressure_resolution, base.length_resolution)


class DrawnValve:
    """The valve with its lag, dead time and deadband drawn per plant and episode (``Actuator``'s
    interface)."""

    is_ideal = False

    def __init__(self, ranges: RigRandomization, dt: float) -> None:
        self.ranges, self.dt = ranges, float(dt)
        self.line = DelayLine(1, ranges.dead_time[1])
        self.figures = _figures(0, ("lag_hz", "dead_time", "deadband"), {})
        self._a, self._w, self._x = np.zeros(0), np.zeros(0), np.zeros(0)

    def fresh(self) -> DrawnValve:
        return DrawnValve(self.ranges, self.dt)

    def draw(self, n: int, rows: np.ndarray, rngs: Any) -> None:
        """New figures for the plants ``rows`` (of n), each from its generator ``rngs[i]``."""
        f, r = self.figures, self.ranges
        if f["dead_time"].size != n:
            real = Actuator.realistic(self.dt)
            self.figures = f = _figures(n, tuple(f), {"lag_hz": real.bandwidth, "dead_time": real.delay,
                                                      "deadband": real.deadband})
            self._a, self._w, self._x = np.zeros(n), np.zeros(n), np.zeros(n)
        for i in rows:
            g = rngs[i]
            f["lag_hz"][i] = bw = r.draw("lag_hz", g)
            f["dead_time"][i] = r.draw("dead_time", g)
            f["deadband"][i] = r.draw("deadband", g)
            self._a[i], self._w[i] = lag_factor(bw, self.dt), lag_mean_weight(bw, self.dt)
        self.line.delay = f["dead_time"]

    def reset(self, n: int, u0: float = 0.0, mask: Any = None) -> None:
        """As ``Actuator.reset``: the plants (``mask``) start at rest at ``u0``, V."""
        rows = np.arange(n) if mask is None else np.flatnonzero(mask)
        self._x[rows] = u0
        self.line.fill(n, rows, np.full((1, n), float(u0)))

    def apply(self, u: Any) -> np.ndarray:
        """As ``Actuator.apply``, each plant with its own figures."""
        u = self.line.push(np.asarray(u, dtype=float)[None])[0]
        mean, self._x = lag_step(u, self._x, self._a, self._w)
        return deadband(mean, self.figures["deadband"])


_PARTS = "valid names are {names} (or {cls}, or a RigRandomization to draw one per episode)"


def sensor_part(sensors: Any, plant: str) -> Sensors | DrawnSensors:
    """The env's sensors: a name of ``SENSOR_SETS`` or ``"randomized"``, a ``Sensors`` or a
    ``RigRandomization``; a fresh part (with its own state)."""
    if sensors is None:
        return Sensors.ideal()
    part = resolve(sensors, {**SENSOR_SETS, "randomized": RigRandomization}, (Sensors, RigRandomization),
                   "sensors = {value!r}; " + _PARTS.replace("{cls}", "a Sensors"),
                   make=lambda f: f() if f is RigRandomization else f(plant))
    return DrawnSensors(part, plant) if isinstance(part, RigRandomization) else part.fresh()


def valve_part(valve_dynamics: Any, dt: float) -> Actuator | DrawnValve:
    """The env's valve dynamics: a name of ``ACTUATORS`` or ``"randomized"``, an ``Actuator`` or a
    ``RigRandomization``; a fresh part (with its own state)."""
    if valve_dynamics is None:
        return Actuator.ideal(dt)
    part = resolve(valve_dynamics, {**ACTUATORS, "randomized": RigRandomization},
                   (Actuator, RigRandomization),
                   "valve_dynamics = {value!r}; " + _PARTS.replace("{cls}", "an Actuator"),
                   make=lambda f: f() if f is RigRandomization else f(dt))
    return DrawnValve(part, dt) if isinstance(part, RigRandomization) else part.fresh()


__all__ = ["DelayLine", "DrawnSensors", "DrawnValve", "RigRandomization", "sensor_part",
           "valve_part"]
