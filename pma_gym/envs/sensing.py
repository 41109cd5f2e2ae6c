"""The rig around the plant, shared by both envs: valve dynamics before the integrator step,
sensors after it. With the ideal parts (the default) nothing here runs and the step is the
thesis' exactly; otherwise the policy's observation is built from the measured pressure and
output, and only from what the sensors give (no velocity on a realistic rig)."""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.envs import rules
from pma_gym.model.actuator import Actuator
from pma_gym.model.rig_randomization import DrawnSensors, DrawnValve, sensor_part, valve_part
from pma_gym.model.sensors import Sensors

#: the observation entries that need a velocity sensor
_RATE_ENTRIES = ("output_rate",)


class Rig:
    """Valve dynamics and sensors of N plants (each env owns one: they keep state).

    Args:
        sensors: ``"ideal"`` (default), ``"realistic"``, a ``Sensors``, or ``"randomized"`` or a
            ``RigRandomization`` (a realistic set drawn per episode).
        valve_dynamics: ``"ideal"`` (default), ``"realistic"``, an ``Actuator`` with the env's dt,
            or ``"randomized"`` or a ``RigRandomization``.
        plant: the plant kind (the realistic sensor set depends on it).
        dt: the env's control step, s.
    """

    def __init__(self, sensors: Any, valve_dynamics: Any, plant: str, dt: float) -> None:
        self.sensors: Sensors | DrawnSensors = sensor_part(sensors, plant)
        self.valve: Actuator | DrawnValve = valve_part(valve_dynamics, dt)
        self.drawn = tuple(part for part in (self.sensors, self.valve) if hasattr(part, "draw"))
        if abs(self.valve.dt - dt) > 1e-15 * dt:
            raise ValueError(
                f"valve_dynamics has dt = {self.valve.dt!r} s; it must be the env's dt = {dt!r} s")
        self.measured = not self.sensors.is_ideal or "ydot" not in self.sensors.provides
        self.ideal_valve = self.valve.is_ideal
        keep = [i for i, name in enumerate(rules.OBS_NAMES)
                if name not in _RATE_ENTRIES or "ydot" in self.sensors.provides]
        self.columns = np.array(keep)
        self.obs_names = tuple(rules.OBS_NAMES[i] for i in keep)

    def reset(self, n: int, mask: Any = None, rngs: Any = None) -> None:
        """Valves of the plants reset (``mask``; all when None) start at rest at 0 V; drawn parts
        draw those plants' figures, plant i from ``rngs[i]``."""
        rows = np.arange(n) if mask is None else np.flatnonzero(mask)
        for part in self.drawn:
            part.draw(n, rows, rngs)
        self.valve.reset(n, 0.0, mask)

    def figures(self, ix: Any) -> dict[str, np.ndarray]:
        """``info["rig"]``: the drawn figures of the plants ``ix`` (copies; empty where nothing is drawn)."""
        return {k: v[ix].copy() for part in self.drawn for k, v in part.figures.items()}

    def valve_voltage(self, u: np.ndarray) -> np.ndarray:
        """The voltage that acts on the plant during this step for the commands ``u``, V."""
        return u if self.ideal_valve else np.asarray(self.valve.apply(u), dtype=float)

    def observe(self, p: np.ndarray, y: np.ndarray, ref: np.ndarray, u: np.ndarray, rng: Any, scale: tuple,
                u_max: float, fresh: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(observation (N, entries) float32, p_meas, y_meas) after a step of all N plants, from
        their true p and y; ``ref`` (4, N) in output units, ``rng`` one generator per plant.
        ``fresh`` marks plants just reset: their delay buffers start at this state first."""
        if fresh is not None and fresh.any():
            self.sensors.reset(p.shape[0], (p, y), None if fresh.all() else fresh)
        return self._observation(*self.sensors.measure(p, y, rng), ref, u, scale, u_max)

    def observe_reset(self, n: int, ix: np.ndarray, p: np.ndarray, y: np.ndarray, ref: np.ndarray,
                      u: np.ndarray, rng: Any, scale: tuple, u_max: float) -> tuple[np.ndarray, ...]:
        """As ``observe`` for the plants ``ix`` (of n) just reset: their delay buffers start at
        this state (the rig was at rest before), and the first reading is of it, as ``observe``
        with ``fresh`` would give."""
        mask = np.zeros(n, dtype=bool)
        mask[ix] = True
        full_p, full_y = np.zeros(n), np.zeros(n)
        full_p[ix], full_y[ix] = p, y
        self.sensors.reset(n, (full_p, full_y), None if mask.all() else mask)
        rows = (ix,) if isinstance(self.sensors, DrawnSensors) else ()
        return self._observation(*self.sensors.read(p, y, rng, *rows), ref, u, scale, u_max)

    def _observation(self, p_m: Any, y_m: Any, ref: np.ndarray, u: np.ndarray, scale: tuple,
                     u_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p_m, y_m = np.asarray(p_m, dtype=float), np.asarray(y_m, dtype=float)
        with np.errstate(all="ignore"):  # the step's own observation rule, on the readings
            entries = rules.observation(p_m, y_m, np.zeros_like(y_m), y_m - ref[0], *ref, u, scale, u_max)
        obs = np.stack(np.broadcast_arrays(*entries), axis=-1).astype(np.float32)
        return obs[:, self.columns], p_m, y_m
