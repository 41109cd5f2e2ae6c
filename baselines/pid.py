"""A PID baseline: what a practitioner would try first (cascaded pressure / position loop).

The valve voltage sets the mass flow, i.e. roughly the pressure *rate*, and the open loop is
unstable (docs/model.md 1.6), so a single PID from length error to voltage is hard to tune. The usual
pneumatic layout is a cascade, implemented here:

* outer PID on the length error e = z - z_d (length units, also for the joint: the env gives the
  reference mapped to length in ``info["ref"]``) commands a pressure
  ``p_cmd = p_ff(z_d) + Kp*e + Ki*int(e) + Kd*(z' - z_d')``, with the feed-forward
  ``p_ff`` the static equilibrium pressure at the desired length (thesis 4.48) of the nominal
  plant, computed with ``pma_gym.model.plant.equilibrium_pressure``;
* inner P loop on pressure: ``U = Kp_p*(p_cmd - p)``, saturated to ±u_max.

The derivative uses the measured rate ``info["zdot"]`` (no numerical differentiation). The
integrator is frozen while the output saturates in the direction that would grow it
(conditional integration anti-windup).

The controller runs N plants at once (``act_batch``, one integrator per plant; a row whose
``info["t"]`` is 0 starts an episode with its integrator cleared); ``act`` is its batch of one.

The gains (``DEFAULT_GAINS``) come from the grid search on the nominal plant in
``benchmarks/tune_pid.py``, whose docstring says how they were chosen.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.observer import StateEstimator
from baselines.readings import VoltagePolicy, batch, reference
from pma_gym.model.muscle import THESIS_LAW, resolve_force_law
from pma_gym.model.plant import equilibrium_pressure
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS, supporting
from pma_gym.validation import check_positive

#: plant -> (Kp [Pa/m], Ki [Pa/(m s)], Kd [Pa s/m], Kp_p [V/Pa]); see the module docstring
DEFAULT_GAINS: dict[str, tuple[float, float, float, float]] = {
    "length": (2e7, 1e8, 1e6, 2e-4),
    "joint": (5e7, 2.5e8, 1e6, 1e-4),
}
#: nominal parameters the gains were tuned on (and the feed-forward uses by default)
NOMINAL = {"length": PMAParams(ms=1.0), "joint": PMAParams(ms=0.75)}


class PID(VoltagePolicy):
    """Cascaded PID position / P pressure controller on the policy protocol.

    Args:
        plant: ``"length"`` or ``"joint"``; ``reset(env)`` takes the env's kind.
        gains: ``(Kp, Ki, Kd, Kp_p)``; default ``DEFAULT_GAINS[plant]``.
        params: nominal parameters for the feed-forward pressure (default ``NOMINAL[plant]``);
            the PID never reads ``info["params"]``.
        observer: ``None`` (default) reads the true p, z, z' from ``info``; ``"eso"`` or ``"hgo"``
            (``baselines.observer``) estimates them from the readings ``info["p_meas"]``,
            ``info["y_meas"]`` that an env with realistic sensors gives.
        feedforward: add the equilibrium pressure of the desired length (default True).
        u_max: output saturation [V]; ``reset(env)`` takes the env's.
        dt: integration step of the integral term [s]; ``reset(env)`` takes the env's ``dt``.
        control_period: period the policy acts at [s]; ``None``: every env step.
    """

    def __init__(
        self,
        plant: str = "joint",
        gains: tuple[float, float, float, float] | None = None,
        params: PMAParams | None = None,
        feedforward: bool = True,
        u_max: float = 5.0,
        dt: float = 1e-3,
        control_period: float | None = None,
        observer: Any = None,
    ) -> None:
        valid = supporting("one_muscle")
        if not isinstance(plant, str) or plant not in valid:
            raise ValueError(f"plant = {plant!r} is not allowed; valid values are {list(valid)}")
        if gains is not None and (len(gains) != 4 or not all(np.isfinite(g) and g >= 0 for g in gains)):
            raise ValueError(f"gains = {gains!r} must be four finite numbers >= 0 (Kp, Ki, Kd, Kp_p)")
        if params is not None and not isinstance(params, PMAParams):
            raise ValueError(f"params must be a PMAParams or None, got {params!r}")
        self.plant = plant
        self._gains_arg, self._params_arg = gains, params
        self.feedforward = bool(feedforward)
        self.u_max = check_positive("u_max", u_max)
        self.dt = check_positive("dt", dt)
        self.control_period = check_positive("control_period", control_period, allow_none=True)
        self._integral: Any = 0.0  # int(e) dt of each plant, (N,) after the first step
        self.force_law: Any = THESIS_LAW  # the feed-forward's; reset(env) takes the env's
        self._estimator: Any = None
        if observer is not None:  # a rig's readings only: p, z and z' from the observer
            self._estimator = StateEstimator(observer, plant)

    @property
    def gains(self) -> tuple[float, float, float, float]:
        return self._gains_arg or DEFAULT_GAINS[self.plant]

    @property
    def params(self) -> PMAParams:
        return self._params_arg or NOMINAL[self.plant]

    def reset(self, env: Any = None) -> None:
        """Clear the integrator; with an env, adopt its plant kind, ``u_max`` and step."""
        self._integral = 0.0
        if self._estimator is not None:
            self._estimator.reset(env, self.control_period)
        if env is None:
            return
        env = getattr(env, "unwrapped", env)
        kind = getattr(env, "plant_kind", None)
        if kind is not None:
            valid = supporting("one_muscle")
            if kind not in valid:
                raise ValueError(f"env.plant_kind = {kind!r}; valid values are {list(valid)}")
            self.plant = kind
        if getattr(env, "u_max", None) is not None:
            self.u_max = float(env.u_max)
        if getattr(env, "dt", None) is not None:
            self.dt = float(self.control_period or env.dt)
        if getattr(env, "force_law", None) is not None:
            self.force_law = resolve_force_law(env.force_law)

    def voltages(self, info: dict) -> Any:
        """The clipped voltages of the plants of ``info``, V: (N,) for a batched env's, one value for
        a single env's (``baselines.readings``); steps each plant's integrator."""
        zd, zd1 = reference(info)[:2]
        if self._estimator is None:
            p, z, zdot = batch(info, "p"), batch(info, "z"), batch(info, "zdot")
        else:
            p, z, zdot = self._estimator(info, self.params)[:3]
        integral = self._integral
        if "t" in info:  # rows at an episode's first step (after an autoreset) start from zero
            integral = integral * (batch(info, "t") != 0.0)
        e = z - zd
        edot = zdot - zd1
        p_ff = feedforward_pressure(self.plant, zd, self.params, self.force_law) if self.feedforward else 0.0
        u_raw = cascade_voltage(self.gains, e, edot, integral, p, p_ff)
        if not np.isfinite(u_raw).all():
            i = int(np.argmin(np.isfinite(np.atleast_1d(u_raw))))
            u_i, z_i, zd_i = (float(np.broadcast_to(v, np.shape(u_raw) or (1,))[i]) for v in (u_raw, z, zd))
            raise ValueError(
                f"PID voltage {u_i!r} at z = {z_i!r} m, z_d = {zd_i!r} m is not finite: its params "
                "(geometry, load) do not fit the plant; pass params=... as the plant's (the scenario's)"
            )
        u = np.minimum(np.maximum(u_raw, -self.u_max), self.u_max)
        self._integral = integrate(integral, e, u, u_raw, self.dt)
        return u


def feedforward_pressure(plant: str, zd: Any, params: PMAParams, law: Any) -> Any:
    """The static equilibrium pressure at the desired length zd (thesis 4.48), Pa."""
    return equilibrium_pressure(zd, PLANTS[plant].load_force(zd, params), params, law)


def cascade_voltage(gains: tuple[float, float, float, float], e: Any, edot: Any, integral: Any, p: Any,
                    p_ff: Any) -> Any:
    """The cascade's unclipped voltage: Kp_p (p_ff + Kp e + Ki int(e) + Kd e' - p), V."""
    kp, ki, kd, kpp = gains
    p_cmd = p_ff + kp * e + ki * integral + kd * edot
    return kpp * (p_cmd - p)


def integrate(integral: Any, e: Any, u: Any, u_raw: Any, dt: float) -> Any:
    """The integral after one step: conditional integration, frozen while the clipped output u
    differs from u_raw in the direction the error would grow it (anti-windup)."""
    grow = (u == u_raw) | ((u_raw > 0) != (e > 0))
    return integral + e * dt * grow  # grow is 0 or 1: adding 0 leaves it exact
