"""Valve mass flow into the muscle: the thesis valve (docs/model.md 1.2) and the physical one
(docs/model.md 4)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from pma_gym.model import ops
from pma_gym.params import PMAParams


def thesis_flow_function(p: Any, params: PMAParams) -> Any:
    """Flow function B(p) = a2*p^a4 - a3*p^a5 of the thesis valve (eq. 4.1-4.3, B.2), s^2/m^2.

    Evaluated as p^a4 * (a2 - a3*p): a5 = a4 + 1 by definition (A.23, A.24), so one power
    instead of two, the same value up to rounding. ``ops.power`` rather than ``**`` so that the
    numba kernels use their vectorisable power (``pma_gym.model.ops``, ``fast_math``).
    """
    return ops.power(p, params.a4) * (params.a2 - params.a3 * p)


def thesis_mass_flow(u: Any, p: Any, params: PMAParams) -> Any:
    """Mass flow of the thesis valve, mdot = a1*U*sign(B)*sqrt(|B|) (eq. 4.1-4.3, B.2), kg/s.

    One formula charges and exhausts, so the pressure may fall below p0 (docs/model.md 1.6).
    """
    b = thesis_flow_function(p, params)
    return params.a1 * u * np.sign(b) * ops.sqrt(np.abs(b))


def _orifice_flow_density(r: Any, params: PMAParams) -> Any:
    """sqrt term of the Saint-Venant orifice equation per unit area and upstream pressure (docs/model.md 4).

    Subsonic for r > b, choked (constant) for r <= b, b = (2/(eta+1))^(eta/(eta-1)).
    """
    eta, rt = params.eta, params.R * params.T
    b = ops.power(2 / (eta + 1), eta / (eta - 1))
    rc = ops.clip(r, b, 1.0)  # the subsonic branch evaluated at the choking ratio is the choked value
    # r^(2/eta) >= r^((eta+1)/eta) on [b, 1]; the floor only guards rounding next to r = 1
    bracket = ops.power(rc, 2 / eta) - ops.power(rc, (eta + 1) / eta)
    return ops.sqrt(np.maximum(2 * eta / (rt * (eta - 1)) * bracket, 0.0))


def physical_mass_flow(u: Any, p: Any, params: PMAParams) -> Any:
    """Mass flow of the physical 5/3 valve (docs/model.md section 4, ISO 6358 / Saint-Venant form), kg/s.

    U > 0 connects supply (ps, T) to the muscle, U < 0 the muscle to ambient p0; orifice area
    c*|U|; subsonic and choked flow. Where the muscle is above the supply (or below ambient) the
    gas flows the other way through the same orifice, so the pressure stays in [p0, ps].
    """
    area = params.c * np.abs(u)
    p_side = ops.where(u >= 0, params.ps, params.p0)  # the port the muscle is connected to
    p_up = np.maximum(p_side, p)
    p_down = np.minimum(p_side, p)
    direction = ops.where(p_side >= p, 1.0, -1.0)  # + into the muscle
    return direction * area * p_up * _orifice_flow_density(p_down / p_up, params)


def physical_valve_voltage(mdot: Any, p: Any, params: PMAParams) -> Any:
    """Voltage that makes the physical valve (docs/model.md 4) deliver mass flow ``mdot`` at pressure p, V.

    The inverse of ``physical_mass_flow`` on each side of zero, where the map is monotone in U:
    charging (mdot > 0) U = mdot / (c*ps*psi(p/ps)); exhausting (mdot < 0)
    U = mdot / (c*p*psi(p0/p)) < 0, psi the orifice flow density of docs/model.md 4. Where no voltage
    can give a flow of that sign (mdot > 0 with p >= ps, mdot < 0 with p <= p0) the answer is
    0 V: any other voltage would only move gas the wrong way (back into the supply, or in from
    the ambient). Near those pressures U grows without bound (callers clip); never inf or NaN.
    """
    mdot, p = np.asarray(mdot, dtype=float), np.asarray(p, dtype=float)
    charging = mdot > 0
    p_safe = np.maximum(p, 1.0)  # Pa; below p0 only the (choked) charging side is used
    gain_in = params.c * params.ps * _orifice_flow_density(p_safe / params.ps, params)
    gain_out = params.c * p_safe * _orifice_flow_density(params.p0 / p_safe, params)
    gain_in = np.where(p < params.ps, gain_in, 0.0)
    gain_out = np.where(p > params.p0, gain_out, 0.0)
    gain = np.where(charging, gain_in, gain_out)
    # the smallest positive gain keeps the quotient finite: |U| <= |mdot| / 1e-300
    with np.errstate(over="ignore"):
        u = np.where(gain > 0, mdot / np.maximum(gain, 1e-300), 0.0)
    return np.clip(u, -np.finfo(float).max, np.finfo(float).max)


VALVES: dict[str, Callable[[Any, Any, PMAParams], Any]] = {
    "thesis": thesis_mass_flow,
    "physical": physical_mass_flow,
}
