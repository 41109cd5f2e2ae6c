"""Observers for the flatness controller: z', z'' from the measured length and pressure.

A rig measures the length (or angle) and the pressure, not the velocity or the acceleration the
thesis controller reads. Two observers, chosen by name from ``OBSERVERS``, estimate
x = (z, z', z'') at the control period dt for a batch of N plants:

* ``"hgo"``: a high-gain observer on the chain z''' = 0 (model-free). Prediction with the exact
  discretisation of the chain, x- = A x, A = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]], then the
  correction x = x- + L (z_meas - z-).
* ``"eso"``: an extended-state observer on the plant's own model: the acceleration is the slip
  model's a(p_meas, z, z') = (F_load - Fm - K z - C z')/ms (force law of the plant) plus an
  estimated disturbance d (held constant over a step). d takes up what the model misses: the
  pressure sensor's offset, stick phases, parameter error. z'' is estimated as a + d.

Both have the same correction gains L, placing the three poles of the error dynamics
(I - L C) A at exp(-omega dt) (a triple pole omega in continuous time, the observer's
bandwidth). Tuning: the noise in the z'' estimate grows as omega^2, its lag behind a
changing z''' as 1/omega. The default omega = 250 rad/s is 10 x the controller's poles
(25 rad/s): the thesis plant is open-loop unstable, and in closed loop with the realistic
sensors (``pma_gym.model.sensors``) a length step was held to a few um from 200 to
300 rad/s, while at 150 rad/s the "hgo" loop oscillated by millimetres and at 400 rad/s the
noise showed (``tests/test_observer.py`` checks 250 rad/s).

With a measurement delay of ``delay`` samples the estimate of the delayed state is predicted
forward by ``delay`` steps of the chain (z'' held), so the controller gets an estimate of now.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.readings import MEASURED_KEYS, batch, model_acceleration
from pma_gym.model.load import LOADS
from pma_gym.model.muscle import ForceLaw, resolve_force_law
from pma_gym.params import PMAParams
from pma_gym.plants import plant_kind
from pma_gym.validation import check_positive, resolve


def chain_matrix(dt: float) -> np.ndarray:
    """Exact discretisation over dt of the triple integrator (z, z', z'') with z''' = 0."""
    return np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])


def observer_gains(omega: float, dt: float) -> np.ndarray:
    """Correction gains L (3,) placing the eigenvalues of (I - L C) A at exp(-omega dt) (triple).

    (I - L C) A = A - L (C A) with C = [1, 0, 0]; Ackermann's formula on the pair (A, C A):
    L = phi(A) O^-1 e3, O = [C A; C A^2; C A^3], phi(s) = (s - lam)^3.
    """
    a = chain_matrix(dt)
    lam = math.exp(-omega * dt)
    ca = a[0]
    obs = np.array([ca, ca @ a, ca @ a @ a])
    eye = np.eye(3)
    phi = (a - lam * eye) @ (a - lam * eye) @ (a - lam * eye)
    return phi @ np.linalg.solve(obs, np.array([0.0, 0.0, 1.0]))


@dataclass
class Observer:
    """Estimates (z, z', z'') of N plants from measured length and pressure (module docstring).

    Args:
        kind: ``"hgo"`` or ``"eso"`` (``OBSERVERS``).
        omega: the observer's bandwidth, rad/s (triple pole), > 0.
        dt: the control period, s.
        delay: the measurement delay in samples, compensated by prediction (>= 0).
        load: ``"vertical"`` or ``"joint"`` (``"eso"`` only: its model's load).
        force_law: the plant's force law (``"eso"`` only).

    ``reset(n, z0)`` starts at rest at the (measured) length z0; ``update(z_meas, p_meas,
    params)`` takes one sample of N plants and returns (z, z', z'') estimates of now. For a
    joint pass the length z (the angle sensor's reading mapped through 4.43).
    """

    kind: str = "hgo"
    omega: float = 250.0
    dt: float = 1e-3
    delay: int = 0
    load: str = "vertical"
    force_law: Any = "thesis"
    _x: np.ndarray | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in OBSERVERS:
            raise ValueError(f"observer = {self.kind!r}; valid names are {sorted(OBSERVERS)}")
        self.omega = check_positive("Observer.omega", self.omega)
        self.dt = check_positive("Observer.dt", self.dt)
        if isinstance(self.delay, bool) or not isinstance(self.delay, (int, np.integer)) or self.delay < 0:
            raise ValueError(f"Observer.delay = {self.delay!r} is not allowed; it must be an integer >= 0")
        if self.load not in LOADS:
            raise ValueError(f"Observer.load = {self.load!r}; valid loads are ['joint', 'vertical']")
        self.force_law: ForceLaw = resolve_force_law(self.force_law)
        self._a = chain_matrix(self.dt)
        self._gain = observer_gains(self.omega, self.dt)
        self._ahead = np.linalg.matrix_power(self._a, self.delay)

    def reset(self, n: int, z0: Any) -> None:
        """N plants at rest at length z0 (m): x = (z0, 0, 0); for ``"eso"`` d = 0."""
        self._x = np.zeros((3, n))
        self._x[0] = z0

    def update(self, z_meas: Any, p_meas: Any = None, params: PMAParams | None = None) -> tuple:
        """One sample: predict, correct with z_meas; (z, z', z'') of now, each (N,) (or scalars)."""
        if self._x is None:
            raise ValueError("Observer.update: call reset(n, z0) first")
        x, a, dt = self._x, self._a, self.dt
        scalar = np.ndim(z_meas) == 0
        if self.kind == "hgo":
            x = a @ x
            acc = x[2]
        else:  # x = (z, z', d); the model's acceleration at the last estimate, held over the step
            if params is None or p_meas is None:
                raise ValueError("observer 'eso' needs the measured pressure and the model's params")
            acc_model = model_acceleration(p_meas, x[0], x[1], params, self.load, self.force_law)
            acc = acc_model + x[2]
            x = np.stack([x[0] + dt * x[1] + 0.5 * dt * dt * acc, x[1] + dt * acc, x[2]])
        x = x + np.outer(self._gain, np.asarray(z_meas, dtype=float) - x[0])
        self._x = x
        if self.kind == "eso":
            acc = model_acceleration(p_meas, x[0], x[1], params, self.load, self.force_law) + x[2]
        else:
            acc = x[2]
        est = self._ahead @ np.stack([x[0], x[1], acc]) if self.delay else np.stack([x[0], x[1], acc])
        if scalar:
            return float(est[0, 0]), float(est[1, 0]), float(est[2, 0])
        return est[0], est[1], est[2]


OBSERVERS = ("eso", "hgo")


def get_observer(observer: str | Observer, **kwargs: Any) -> Observer:
    """An ``Observer`` from a name of ``OBSERVERS`` (with keyword settings) or the object itself."""
    return resolve(observer, OBSERVERS, Observer, "observer = {value!r}; valid names are {names}",
                   make=lambda name: Observer(kind=name, **kwargs))


class StateEstimator:
    """What a controller on a rig knows: (p, z, z', z'') of N plants from the readings in
    ``info`` (``p_meas``, ``y_meas``), the joint's angle mapped to the length (4.43), through an
    observer started on the episode's first reading. Used by the flatness controller and PID.

    Args:
        observer: a name of ``OBSERVERS`` or an ``Observer``.
        plant: ``"length"`` or ``"joint"``.
        force_law: the plant's force law (the ``"eso"`` model's).
    """

    MEASURED_KEYS = MEASURED_KEYS

    def __init__(self, observer: str | Observer, plant: str, force_law: Any = "thesis") -> None:
        if isinstance(observer, str) and observer not in OBSERVERS:
            raise ValueError(f"observer = {observer!r}; valid names are {sorted(OBSERVERS)}")
        self.spec, self.plant, self.force_law = observer, plant, force_law
        self.dt, self.delay = 1e-3, 0
        self._observer: Observer | None = None

    def reset(self, env: Any = None, control_period: float | None = None) -> None:
        """A new episode; with an env, take its control period, sensor delay and force law."""
        self._observer = None
        if env is not None:
            self.plant = getattr(env, "plant_kind", self.plant)
            self.force_law = getattr(env, "force_law", self.force_law)
            self.dt = float(control_period or getattr(env, "dt", self.dt))
            self.delay = int(getattr(getattr(env, "sensors", None), "delay", self.delay))

    def __call__(self, info: dict, params: PMAParams) -> tuple[Any, Any, Any, Any]:
        try:
            p, y = (np.atleast_1d(batch(info, k)) for k in self.MEASURED_KEYS)
        except KeyError:
            raise ValueError(f"an observer needs the measured values {list(self.MEASURED_KEYS)} in info "
                             "(an env with sensors other than the ideal ones gives them)") from None
        kind = plant_kind(self.plant)
        z = kind.to_length(y, params)
        if self._observer is None:
            self._observer = self.spec if isinstance(self.spec, Observer) else get_observer(
                self.spec, dt=self.dt, delay=self.delay, load=kind.load, force_law=self.force_law)
            self._observer.reset(z.shape[0], z)
        return (p, *self._observer.update(z, p, params))
