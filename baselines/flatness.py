"""The thesis' flatness-based tracking controller (thesis chapter 5, docs/model.md section 2).

The plant has relative degree 3 = its order, so it is exactly input-output linearisable: the
third derivative of the length is affine in the valve mass flow,

    z''' = psi6 - dV/dz * a7 / (ms*V) * mdot,

where ``psi6`` collects the drift terms (5.35-5.38, B.2 code). Prescribing z''' = nu with the
stabilising outer loop nu = yd''' + K2*(yd'' - y'') + K1*(yd' - y') + K0*(yd - y) (5.23-5.36)
gives an error that decays with the chosen poles. The controller here is split in three pure
array functions so that a batched vector env can call them for N plants at once:

* ``outer_loop``: nu from the reference and the measured (or reconstructed) output derivatives;
* ``required_mass_flow``: the mass flow that makes z''' = nu (unique for every valve);
* ``voltage_for_mass_flow``: the inverse of the valve map at the current pressure.

``flatness_voltage`` composes them; ``FlatnessController`` wraps it on the policy protocol
``pma_gym.rollout.Policy``. All physics comes from ``pma_gym.model``; nothing is re-derived here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from baselines.observer import StateEstimator
from baselines.readings import ParamsReader, VoltagePolicy, batch, model_acceleration, reference
from pma_gym.model.muscle import (
    THESIS_LAW,
    ForceLaw,
    muscle_volume,
    muscle_volume_slope,
    resolve_force_law,
)
from pma_gym.model.valve import physical_valve_voltage, thesis_flow_function
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS, PlantKind, plant_of_load, supporting
from pma_gym.validation import check_choice, check_positive

KNOWLEDGE = ("oracle", "nominal")
ACCELERATION = ("measured", "model")

# smallest |d mdot / dU| (kg/(s V)) and |dV/dz| (m^2) used as divisors: where the valve gain
# vanishes (p -> ps with the thesis valve, B(p) -> 0) or the volume slope does (z -> h/sqrt(3)),
# the required voltage is unbounded; the divisor is floored so the answer saturates, never NaN.
_TINY_GAIN = 1e-30
_TINY_SLOPE = 1e-12


def gains_from_poles(poles: Sequence[complex]) -> tuple[float, float, float]:
    """Outer-loop gains (K0, K1, K2) placing the error poles at P1..P3 (thesis 5.32-5.34).

    K2 = -(P1+P2+P3), K1 = P1P2 + P2P3 + P1P3, K0 = -P1P2P3; poles -25, -25, -25 give
    (15625, 1875, 75) (Table 5.1). Complex poles must come as a conjugate pair.
    """
    try:
        pts = [complex(p) for p in poles]
    except (TypeError, ValueError):
        raise ValueError(f"poles = {poles!r}: need three numbers, complex ones conjugate") from None
    if len(pts) != 3:
        raise ValueError(f"poles = {poles!r}: need exactly three poles (the plant has order 3)")
    if any(p.real >= 0 for p in pts):
        raise ValueError(f"poles = {poles!r}: every pole must have a negative real part")
    p1, p2, p3 = pts
    k2, k1, k0 = -(p1 + p2 + p3), p1 * p2 + p2 * p3 + p1 * p3, -(p1 * p2 * p3)
    if max(abs(k.imag) for k in (k0, k1, k2)) > 1e-9 * max(1.0, abs(k0)):
        raise ValueError(f"poles = {poles!r}: complex poles must come as a conjugate pair")
    return float(k0.real), float(k1.real), float(k2.real)


def outer_loop(z: Any, zdot: Any, zddot: Any, ref: Sequence[Any], gains: Sequence[float]) -> Any:
    """nu = yd''' + K2*(yd'' - y'') + K1*(yd' - y') + K0*(yd - y) (thesis 5.36, sign of B.2), m/s^3."""
    yd, yd1, yd2, yd3 = ref
    k0, k1, k2 = gains
    return yd3 + k2 * (yd2 - zddot) + k1 * (yd1 - zdot) + k0 * (yd - z)


def required_mass_flow(
    nu: Any, p: Any, z: Any, zdot: Any, zddot: Any, params: PMAParams, load: str | PlantKind = "vertical",
    force_law: str | ForceLaw = "thesis",
) -> Any:
    """Mass flow that makes z''' = nu (thesis 5.35-5.38 solved for mdot = psi1*U), kg/s.

    Differentiating ms*z'' = F_load - Fm(p, z) - K*z - C*z' once, with pdot from (4.6):
    ms*z''' = dF_load/dt - dFm/dp*(a7*mdot - chi*p*dV/dz*z')/V - dFm/dz*z' - K*z' - C*z''.
    So with psi3 = chi/V*p*dV/dz*z', psi4 = -dFm/dz/ms*z' - K/ms*z' - C/ms*z'' [+ dFext/dt/ms,
    joint, 5.40] and psi6 = dFm/dp/ms*psi3 + psi4: z''' = psi6 - dFm/dp*a7/(ms*V)*mdot, and
    mdot = (psi6 - nu)*ms*V/(a7*dFm/dp), exact for any force law linear in p (the partials come
    from the ``ForceLaw``). For the thesis law (dFm/dp = dV/dz, -dFm/dz = 2*a10*(p - p0)*z) the
    thesis' own expression (B.2) is evaluated, operation for operation.
    """
    law = resolve_force_law(force_law)
    ms = params.ms
    vol = muscle_volume(z, params)
    slope = muscle_volume_slope(z, params)
    psi3 = params.chi / vol * p * slope * zdot
    if law is THESIS_LAW:  # B.2 as written, so the thesis voltages stay the same bit for bit
        gain = slope
        psi4 = (2.0 / ms * params.a10 * (p - params.p0) * z * zdot
                - params.K / ms * zdot - params.C / ms * zddot)
    else:
        gain = law.dforce_dp(p, z, params)
        psi4 = -law.dforce_dz(p, z, params) / ms * zdot - params.K / ms * zdot - params.C / ms * zddot
    load_rate = plant_of_load(load).load_force_rate  # a ValueError naming the valid loads
    if load_rate is not None:
        psi4 = psi4 + load_rate(z, zdot, params) / ms
    psi6 = gain / ms * psi3 + psi4
    gain = np.maximum(gain, _TINY_SLOPE)
    return (psi6 - nu) * ms * vol / (params.a7 * gain)


def thesis_voltage_for_mass_flow(mdot: Any, p: Any, params: PMAParams) -> Any:
    """Inverse of the thesis valve mdot = a1*U*sign(B)*sqrt(|B|) (eq. 4.1-4.3) at pressure p, V.

    psi1 = a1*sqrt(B(p)) (5.35) is the valve gain d mdot/dU; above the supply pressure B < 0 and
    the gain changes sign, as in the plant's valve. Near p = ps the gain vanishes; it is floored
    at a tiny magnitude so the voltage saturates instead of becoming inf or NaN.
    """
    b = thesis_flow_function(p, params)
    gain = params.a1 * np.sqrt(np.abs(b))
    gain = np.maximum(gain, _TINY_GAIN) * np.where(b < 0, -1.0, 1.0)
    return mdot / gain


#: inverse valve maps (mdot, p, params) -> U, one per valve of ``pma_gym.model.valve.VALVES``
VALVE_INVERSES: dict[str, Callable[[Any, Any, PMAParams], Any]] = {
    "thesis": thesis_voltage_for_mass_flow,
    "physical": physical_valve_voltage,  # docs/model.md 4
}


def voltage_for_mass_flow(
    mdot: Any, p: Any, params: PMAParams, valve: str = "thesis", u_max: float = np.inf
) -> Any:
    """The voltage giving mass flow ``mdot`` at pressure ``p`` through ``valve``, clipped to ±u_max, V."""
    if valve not in VALVE_INVERSES:
        raise ValueError(
            f"valve = {valve!r} has no inverse in the flatness controller yet; "
            f"valid valves are {sorted(VALVE_INVERSES)}"
        )
    u = VALVE_INVERSES[valve](mdot, p, params)
    return np.minimum(np.maximum(u, -u_max), u_max)


def flatness_voltage(
    p: Any,
    z: Any,
    zdot: Any,
    zddot: Any,
    ref: Sequence[Any],
    params: PMAParams,
    gains: Sequence[float] = (15625.0, 1875.0, 75.0),
    load: str | PlantKind = "vertical",
    valve: str = "thesis",
    u_max: float = np.inf,
    force_law: str | ForceLaw = "thesis",
) -> Any:
    """Flatness-based control voltage U = (nu - psi6)/psi5 (thesis 5.35-5.38, docs/model.md 2), V.

    Args:
        p, z, zdot, zddot: pressure [Pa], length [m] and its two derivatives, any batch shape.
        ref: (yd, yd', yd'', yd''') in length units (for the joint, mapped from the angle).
        params: the parameters the controller believes (fields may be arrays of the batch shape).
        gains: (K0, K1, K2) of the outer loop (``gains_from_poles``).
        load: ``"vertical"`` or ``"joint"`` (adds dFext/dt, 5.40), or a plant kind (its load).
        valve: which valve map to invert (``"thesis"`` or ``"physical"``, ``VALVE_INVERSES``).
        u_max: saturation of the result; never NaN, also where the valve gain vanishes.
        force_law: the muscle force law of the plant (``"thesis"``, ``"physical"`` or a
            ``ForceLaw``, ``pma_gym.model.muscle.FORCE_LAWS``).
    """
    nu = outer_loop(z, zdot, zddot, ref, gains)
    mdot = required_mass_flow(nu, p, z, zdot, zddot, params, load, force_law)
    return voltage_for_mass_flow(mdot, p, params, valve, u_max)


class FlatnessController(VoltagePolicy):
    """The thesis' flatness-based controller on the policy protocol (``reset``, ``act``).

    Args:
        plant: ``"length"`` (vertical mass) or ``"joint"``; ``reset(env)`` takes the env's kind.
        poles: the three error poles (default -25 x3: K2 = 75, K1 = 1875, K0 = 15625, Table 5.1).
        knowledge: ``"oracle"``: the controller uses the plant's current parameters from
            ``info["plant_params"]`` (or ``info["params"]``) each step, as the thesis does (it
            sees every mass, ps or T step);
            ``"nominal"``: it uses ``params`` (default ``PMAParams()``, i.e. Table 4.1 with
            ms = 1.0 kg) and is blind to the scenario's initial values and steps; pass e.g.
            ``PMAParams(ms=0.75)`` to give it the right nominal mass.
        acceleration: ``"measured"`` (default, the thesis): the plant's own z'' from
            ``info["zddot"]``, zero in stick; ``"model"``: reconstructed as (F_net - C*z')/ms
            from p, z, z' with the controller's parameters (can lock in stick, docs/model.md 2).
        params: the nominal parameters (used by ``knowledge="nominal"``).
        u_max: output saturation [V]; ``reset(env)`` takes the env's ``u_max``.
        valve: the valve map to invert (``"thesis"`` or ``"physical"``); ``reset(env)`` takes the env's valve.
        control_period: period the policy acts at [s]; ``None``: every env step.
        force_law: the plant's muscle force law (``"thesis"``, ``"physical"`` or a ``ForceLaw``);
            ``reset(env)`` takes the env's ``force_law`` where it has one.
        observer: ``None`` (the thesis: read the true p, z, z', z'' from ``info``), or an
            observer name (``"hgo"``, ``"eso"``, ``baselines.observer``) or ``Observer``: then
            the controller reads only the measured pressure and output ``info["p_meas"]``,
            ``info["y_meas"]`` and estimates z', z''; ``reset(env)`` takes the observer's period
            from the env's ``dt`` (or ``control_period``) and its delay from ``env.sensors.delay``.

    ``act_batch(obs, info)`` reads ``p, z, zdot, zddot, ref`` (length units) and, for the oracle,
    the parameters from a batched env's ``info`` and returns ``(N, 1)`` float32 voltages in
    [-u_max, u_max]; ``act(obs, info)`` is its batch of one (``baselines.readings``).
    """

    def __init__(
        self,
        plant: str = "joint",
        poles: Sequence[complex] = (-25.0, -25.0, -25.0),
        knowledge: str = "oracle",
        acceleration: str = "measured",
        params: PMAParams | None = None,
        u_max: float = 5.0,
        valve: str = "thesis",
        control_period: float | None = None,
        force_law: str | ForceLaw = "thesis",
        observer: Any = None,
    ) -> None:
        self.plant = check_choice("plant", plant, supporting("one_muscle"))
        self.gains = gains_from_poles(poles)
        self.poles = tuple(poles)
        self.knowledge = check_choice("knowledge", knowledge, KNOWLEDGE)
        self.acceleration = check_choice("acceleration", acceleration, ACCELERATION)
        if params is not None and not isinstance(params, PMAParams):
            raise ValueError(f"params must be a PMAParams or None, got {params!r}")
        self.params = params or PMAParams()
        self.u_max = check_positive("u_max", u_max)
        self.valve = check_choice("valve", valve, tuple(VALVE_INVERSES))
        self.control_period = check_positive("control_period", control_period, allow_none=True)
        self.force_law = resolve_force_law(force_law)
        self._observer_spec = observer
        self._estimator: Any = None
        if observer is not None:
            self._estimator = StateEstimator(observer, plant, self.force_law)
            self._estimator.dt = float(control_period or 1e-3)
        self._read_params = ParamsReader()

    @property
    def load(self) -> PlantKind:
        """The plant kind whose load the controller inverts (its load force and its rate)."""
        return PLANTS[self.plant]

    def reset(self, env: Any = None) -> None:
        """Start an episode; with an env, adopt its plant kind, ``u_max`` and valve."""
        self._read_params.reset()
        if self._estimator is not None:  # started on the first reading of the episode
            self._estimator.reset()
        if env is None:
            return
        env = getattr(env, "unwrapped", env)
        kind = getattr(env, "plant_kind", None)
        if kind is not None:
            self.plant = check_choice("env.plant_kind", kind, supporting("one_muscle"))
        if getattr(env, "u_max", None) is not None:
            self.u_max = float(env.u_max)
        valve = getattr(env, "valve", None)
        if isinstance(valve, str):
            self.valve = check_choice("env.valve", valve, tuple(VALVE_INVERSES))
        law = getattr(env, "force_law", None)
        if law is not None:
            self.force_law = resolve_force_law(law)
        if self._estimator is not None:
            self._estimator.reset(env, self.control_period)

    def voltages(self, info: dict) -> Any:
        """The clipped control voltages of the plants of ``info``, V: (N,) for a batched env's,
        one value for a single env's (``baselines.readings``)."""
        par = self.params if self.knowledge == "nominal" else self._read_params(info)
        if self._estimator is not None:
            p, z, zdot, zddot = self._estimator(info, par)
        else:
            p, z, zdot = batch(info, "p"), batch(info, "z"), batch(info, "zdot")
            if self.acceleration == "measured":
                zddot = batch(info, "zddot")
            else:
                zddot = model_acceleration(p, z, zdot, par, self.load, self.force_law)
        return flatness_voltage(p, z, zdot, zddot, reference(info), par, self.gains, self.load,
                                self.valve, self.u_max, self.force_law)

    def voltage(self, info: dict) -> float:
        """The control voltage of the one plant of a single env's ``info`` (row 0 of ``voltages``), V."""
        return float(np.ravel(self.voltages(info))[0])
