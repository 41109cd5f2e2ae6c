"""Sensors of a rig: a length or angle sensor and a pressure transducer, with a delay.

The plant's true state stays in ``info``; ``Sensors.measure`` gives what a rig would read:

    y_meas = Q_ry(y + n_y),        n_y ~ N(0, length_noise^2)
    p_meas = Q_rp(p + offset + n_p),  n_p ~ N(0, pressure_noise^2)

Q_r(x) = r * round(x / r) is an ADC of step r (r = 0: none). The noise is added to the analogue
signal before the converter, as on a rig. Both readings are then delayed by ``delay`` samples
(a ring buffer per plant): ``measure`` at step k returns the reading of the state of step
k - delay. Because the noise is white, delaying the true signal and adding the noise at the
output (what is done here) has the same statistics as delaying noisy readings, and the first
``delay`` readings after ``reset`` are readings of the initial state, as on a rig at rest.

All arrays are batches of N plants, shape (N,); randomness comes only from the generator
passed to ``measure``. ``Sensors.ideal()`` (the default) returns its inputs unchanged.

``"realistic"`` (``SENSOR_SETS``), for the thesis' rig with a 1 kHz controller:

* pressure: a Festo SPAU-P10R piezoresistive transmitter (part 8003350, data sheet of
  2020-04-29; it reads gauge pressure, added to p0 here): range 0 ... 10 bar, 12 bit ADC
  (step 10 bar / 4096 = 244 Pa), repetition accuracy +-0.3 %FS = 3 kPa, taken as the noise
  standard deviation (conservative: the band as one sigma), accuracy +-1.5 %FS = 15 kPa,
  taken as a constant offset (its worst case), rise time 3 ms;
* length: a linear potentiometer over the 100 mm stroke read by a 12 bit ADC, step
  0.1 m / 4096 = 24.4 um, noise of half a step, 12.2 um (a generic figure, not a data sheet);
  angle (joint): a 12 bit absolute encoder, 2 pi / 4096 = 1.53 mrad, no further noise;
* delay: 2 samples = 2 ms, the transmitter's 3 ms rise time (a lag of time constant
  3 ms / 2.2 = 1.4 ms, 10-90 %) rounded to a dead time of whole samples;
* no velocity or acceleration sensor (``provides``: p and y only).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pma_gym.validation import check_nonnegative, is_number, resolve

Generators = np.random.Generator | Sequence[np.random.Generator]

#: what a sensor set gives: the measured output and pressure always; velocity and
#: acceleration only where the rig is assumed to measure them (the ideal set)
QUANTITIES = ("p", "y", "ydot", "yddot")


def quantize(x: np.ndarray, step: float) -> np.ndarray:
    """An ADC of resolution ``step``: step * round(x / step) (round half to even); step 0: x."""
    return x if step == 0 else step * np.round(x / step)


@dataclass(frozen=True)
class Sensors:
    """Length/angle sensor and pressure transducer with white noise, offset, ADC step and delay.

    Args:
        length_noise: standard deviation of the output sensor's noise, m (length) or rad (joint).
        length_resolution: ADC step of the output sensor (0: none), same unit.
        pressure_noise: standard deviation of the pressure noise, Pa.
        pressure_offset: constant offset of the pressure reading, Pa (any sign).
        pressure_resolution: ADC step of the pressure reading (0: none), Pa.
        delay: measurement delay in samples (an integer >= 0).
        velocity: whether the rig also gives the output's velocity and acceleration (exactly);
            only the ideal set does. The env decides its observation layout from ``provides``.

    Bad values raise ``ValueError`` naming the value and what is allowed.
    """

    length_noise: float = 0.0
    length_resolution: float = 0.0
    pressure_noise: float = 0.0
    pressure_offset: float = 0.0
    pressure_resolution: float = 0.0
    delay: int = 0
    velocity: bool = True
    _state: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("length_noise", "length_resolution", "pressure_noise", "pressure_resolution"):
            object.__setattr__(self, name, check_nonnegative(f"Sensors.{name}", getattr(self, name)))
        off = self.pressure_offset
        if not (is_number(off) and math.isfinite(off)):
            raise ValueError(f"Sensors.pressure_offset = {off!r} Pa is not allowed; it must be finite")
        object.__setattr__(self, "pressure_offset", float(off))
        delay = check_nonnegative("Sensors.delay", self.delay, integer=True, note=" (samples)")
        object.__setattr__(self, "delay", delay)
        if not isinstance(self.velocity, bool):
            raise ValueError(f"Sensors.velocity = {self.velocity!r} is not allowed; it must be True or False")

    @classmethod
    def ideal(cls, plant: str = "length") -> Sensors:
        """Exact readings of p, y, y' and y'' with no delay (the thesis; the default), for any plant."""
        return cls()

    @classmethod
    def realistic(cls, plant: str = "length") -> Sensors:
        """The rig of the module docstring: SPAU pressure transmitter, 12 bit length or angle sensor."""
        from pma_gym.plants import require  # the table imports the model

        res, noise = require(plant, "one_muscle", "Sensors.realistic").output_sensor
        return cls(length_noise=noise, length_resolution=res, pressure_noise=3000.0,
                   pressure_offset=15000.0, pressure_resolution=10e5 / 4096, delay=2, velocity=False)

    def fresh(self) -> Sensors:
        """An unstarted copy with the same settings (its own delay buffer): one per env."""
        return dataclasses.replace(self)

    @property
    def is_ideal(self) -> bool:
        """True where ``measure`` returns its inputs unchanged."""
        return (self.length_noise == self.length_resolution == self.pressure_noise == 0.0
                and self.pressure_offset == self.pressure_resolution == 0.0 and self.delay == 0)

    @property
    def provides(self) -> tuple[str, ...]:
        """The quantities this sensor set gives (``QUANTITIES``): p, y and, if ``velocity``, y', y''."""
        return QUANTITIES if self.velocity else QUANTITIES[:2]

    # --- state: the ring buffer of the last ``delay`` true (p, y) per plant ---
    def reset(self, n: int, first_measurement: tuple[Any, Any], mask: Any = None) -> None:
        """Start N plants (or only those where ``mask`` is true) from the true (p, y) of their reset.

        The delay buffer is filled with that state: the rig was at rest before t = 0.
        """
        if self.delay == 0:
            return
        p0, y0 = (np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in first_measurement)
        st = self._state
        if mask is None or "buf" not in st or st["buf"].shape[2] != n:
            if mask is not None and ("buf" not in st or st["buf"].shape[2] != n):
                raise ValueError("Sensors.reset with a mask needs an earlier reset of the same N plants")
            st["buf"] = np.empty((self.delay, 2, n))
            st["buf"][:, 0], st["buf"][:, 1] = p0, y0
            st["head"] = 0
        else:
            m = np.asarray(mask, dtype=bool)
            st["buf"][:, 0, m], st["buf"][:, 1, m] = p0[m], y0[m]

    def measure(self, p: Any, y: Any, rng: Generators) -> tuple[Any, Any]:
        """(p_meas, y_meas) for the true pressure p [Pa] and output y of N plants at this sample.

        Where there is noise, draws a (2, N) block of standard normals from ``rng`` (row 0:
        pressure, row 1: output), or, with a sequence of N generators (one per plant, as the
        vector env keeps), 2 from each: then plant i of a batch reads exactly what a single
        plant with generator i reads. No draws without noise; the ideal set returns ``p`` and
        ``y`` themselves.
        """
        if self.is_ideal:
            return p, y
        p = np.asarray(p, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.delay:
            st = self._state
            if "buf" not in st or st["buf"].shape[2:] != p.shape:
                raise ValueError(f"Sensors.measure: call reset(n, first_measurement) first (n = {p.shape})")
            h = st["head"]
            old = st["buf"][h].copy()
            st["buf"][h, 0], st["buf"][h, 1] = p, y
            st["head"] = (h + 1) % self.delay
            p, y = old[0], old[1]
        return self.read(p, y, rng)

    def read(self, p: Any, y: Any, rng: Generators) -> tuple[Any, Any]:
        """One reading of the given (p, y) with noise, offset and ADC, no delay (what ``measure``
        does after its buffer; also the first reading of plants just reset)."""
        if self.is_ideal:
            return p, y
        noisy = bool(self.pressure_noise or self.length_noise)
        return reading(p, y, rng if noisy else None, self.pressure_noise, self.length_noise,
                       self.pressure_offset, self.pressure_resolution, self.length_resolution)


def reading(p: Any, y: Any, rng: Generators | None, pressure_noise: Any, length_noise: Any, offset: Any,
            pressure_resolution: float, length_resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """(p_meas, y_meas) of the true (p, y) of N plants, undelayed (the module docstring's rule);
    the figures are numbers or (N,) arrays, one per plant. ``rng`` None: no noise and no draws;
    else a (2, N) block of standard normals as ``Sensors.measure`` describes."""
    p = np.asarray(p, dtype=float)
    y = np.asarray(y, dtype=float)
    if rng is not None:
        if isinstance(rng, np.random.Generator):
            noise = rng.standard_normal((2,) + p.shape)
        else:
            if len(rng) != p.size:
                raise ValueError(f"Sensors.measure: {len(rng)} generators for {p.size} plants")
            noise = np.stack([g.standard_normal(2) for g in rng], axis=1).reshape((2,) + p.shape)
        p = p + pressure_noise * noise[0]
        y = y + length_noise * noise[1]
    return quantize(p + offset, pressure_resolution), quantize(y, length_resolution)


SENSOR_SETS = {"ideal": Sensors.ideal, "realistic": Sensors.realistic}


def get_sensors(sensors: str | Sensors | None, plant: str = "length") -> Sensors:
    """A ``Sensors`` from a name of ``SENSOR_SETS``, the object itself or None (ideal)."""
    if sensors is None:
        return Sensors.ideal()
    return resolve(sensors, SENSOR_SETS, Sensors,
                   "sensors = {value!r}; valid names are {names} (or a Sensors)",
                   make=lambda factory: factory(plant))
