"""The MIMO flatness controller of the antagonistic joint (docs/model.md 11.4).

The flat outputs are the angle theta (relative degree 3) and the co-contraction y2, the pressure
sum sigma = p1 + p2 or the stiffness S (relative degree 1). Their highest derivatives are affine
in the two mass flows, (theta''', y2') = f + D w, with D regular everywhere on the muscles'
branch, so prescribing them as

    nu1 = theta_d''' + 3 lam (theta_d'' - theta'') + 3 lam^2 (theta_d' - omega) + lam^3 (theta_d - theta)
    nu2 = y2_d' + lam2 (y2_d - y2)

and solving w = D^-1 (nu - f) gives the error dynamics (s + lam)^3 and (s + lam2). Each mass flow
is then turned into a voltage by that valve's own inverse (``baselines.flatness``). Where a valve
saturates (or cannot give the flow's sign: charging at the supply pressure, venting at ambient),
the angle comes first: the co-contraction row is dropped, the saturated valve's flow is what it
can deliver, and the angle row is solved with the other valve.

Everything is batch-first: states of any (common) shape in, two voltage arrays out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines.flatness import KNOWLEDGE, VALVE_INVERSES, voltage_for_mass_flow
from pma_gym.model import antagonist as ant
from pma_gym.model.valve import VALVES
from pma_gym.params import PMAParams
from pma_gym.validation import check_positive

ACCELERATIONS = ("measured", "model")


def outer_loop(theta: Any, omega: Any, theta_dd: Any, y2: Any, theta_ref: tuple, y2_ref: tuple,
               lam: float, lam2: float) -> tuple[Any, Any]:
    """(nu1, nu2) of the error poles -lam (triple) and -lam2 (J18): rad/s^3 and y2's unit per s."""
    td, td1, td2, td3 = theta_ref
    yd, yd1 = y2_ref
    nu1 = td3 + 3 * lam * (td2 - theta_dd) + 3 * lam**2 * (td1 - omega) + lam**3 * (td - theta)
    return nu1, yd1 + lam2 * (yd - y2)


def solve_mass_flows(nu1: Any, nu2: Any, f: tuple, d: tuple) -> tuple[Any, Any]:
    """w = D^-1 (nu - f) (J19) for the drift f = (f1, f2) and D = (d11, d12, d21, d22), kg/s."""
    d11, d12, d21, d22 = d
    det = d11 * d22 - d12 * d21  # > 0 on the branch (docs/model.md 11.3)
    e1, e2 = nu1 - f[0], nu2 - f[1]
    return (d22 * e1 - d12 * e2) / det, (d11 * e2 - d21 * e1) / det


def required_mass_flows(nu1: Any, nu2: Any, theta: Any, omega: Any, theta_dd: Any, p1: Any, p2: Any,
                        params: PMAParams, joint: ant.AntagonistParams,
                        output: str = "sigma") -> tuple[Any, Any]:
    """The mass flows [kg/s] that give the angle's third derivative nu1 and y2' = nu2 (J19)."""
    f = ant.drift(theta, omega, theta_dd, p1, p2, params, joint, output)
    return solve_mass_flows(nu1, nu2, f, ant.decoupling_matrix(theta, params, joint, output))


def angle_first(u: np.ndarray, sat: np.ndarray, nu1: Any, f1: Any, d11: Any, d12: Any, p: np.ndarray,
                params: PMAParams, valve: str, u_max: float) -> tuple[Any, Any]:
    """The angle-first rule under saturation (docs/model.md 11.4): where exactly one valve cannot
    deliver its flow, that valve gives what it can (its clipped voltage's flow) and the other valve
    alone solves the angle row d11 w1 + d12 w2 = nu1 - f1; elsewhere the voltages are kept.

    ``u``, ``sat``, ``p``: both valves' clipped voltages, saturation flags and pressures stacked
    on a leading axis of 2 (one valve call serves both muscles)."""
    given = VALVES[valve](u, p, params)  # what each valve delivers at its clipped voltage
    rest = nu1 - f1
    other = np.stack([(rest - d12 * given[1]) / d11, (rest - d11 * given[0]) / d12])  # the other serves theta
    alt = voltage_for_mass_flow(other, p, params, valve, u_max)
    only = sat & ~sat[::-1]  # only[0]: valve 1 alone saturated
    return np.where(only[1], alt[0], u[0]), np.where(only[0], alt[1], u[1])


def _saturated(w: Any, p: Any, params: PMAParams, valve: str, u_max: float) -> tuple[Any, Any]:
    """(clipped voltage, whether the valve cannot deliver w): beyond u_max, or no voltage of the
    flow's sign exists (the physical valve's 0 V answer for a nonzero flow)."""
    raw = VALVE_INVERSES[valve](w, p, params)
    impossible = (raw == 0.0) & (w != 0.0)
    return np.clip(raw, -u_max, u_max), (np.abs(raw) > u_max) | impossible


def antagonist_voltages(theta: Any, omega: Any, p1: Any, p2: Any, theta_ref: tuple, y2_ref: tuple,
                        params: PMAParams, joint: ant.AntagonistParams, theta_dd: Any = None,
                        output: str = "sigma", valve: str = "physical", u_max: float = 5.0,
                        lam: float = 25.0, lam2: float = 25.0, priority: Any = True) -> tuple[Any, Any]:
    """The two valve voltages [V] of the MIMO flatness controller (J17-J20, angle-first rule).

    Args:
        theta, omega, p1, p2: the state (rad, rad/s, Pa absolute), any common batch shape.
        theta_ref: (theta_d, theta_d', theta_d'', theta_d''').
        y2_ref: (y2_d, y2_d') of the co-contraction output: sigma in Pa or S in N m/rad.
        params, joint: what the controller believes (model link mass and inertia in ``joint``).
        theta_dd: the measured angular acceleration, or None for the model's (J17), which uses
            the believed link: with a wrong mass it leaves the standing error of (J23).
        output: ``"sigma"`` (p1 + p2, default) or ``"stiffness"`` (S).
        valve: the valve map to invert, ``"physical"`` or ``"thesis"``.
        priority: the angle-first rule under saturation (bool, or a bool array of the batch shape).
    """
    if theta_dd is None:
        theta_dd = ant.slip_acceleration(theta, omega, p1, p2, params, joint)
    y2 = ant.co_contraction(theta, p1, p2, params, joint, output)
    nu1, nu2 = outer_loop(theta, omega, theta_dd, y2, theta_ref, y2_ref, lam, lam2)
    f = ant.drift(theta, omega, theta_dd, p1, p2, params, joint, output)
    d = ant.decoupling_matrix(theta, params, joint, output)
    w1, w2 = solve_mass_flows(nu1, nu2, f, d)
    shape = np.broadcast(w1, w2, p1, p2).shape  # both valves stacked: one valve call serves both
    p = np.stack([np.broadcast_to(p1, shape), np.broadcast_to(p2, shape)])
    u, sat = _saturated(np.stack([np.broadcast_to(w1, shape), np.broadcast_to(w2, shape)]), p, params, valve,
                        u_max)
    v1, v2 = angle_first(u, sat, nu1, f[0], d[0], d[1], p, params, valve, u_max)
    keep = np.asarray(priority, dtype=bool)
    return np.where(keep, v1, u[0]), np.where(keep, v2, u[1])


def _choice(name: str, value: Any, allowed: tuple) -> Any:
    if value not in allowed:
        raise ValueError(f"{name} = {value!r} is not allowed; valid values are {list(allowed)}")
    return value


def _flags(name: str, value: Any, true_name: str | None = None, allowed: tuple = ()) -> np.ndarray:
    """A bool or bool array of the batch shape (or, for ``acceleration``, a name from ``allowed``)."""
    if isinstance(value, str) and value in allowed:
        return np.asarray(value == true_name)
    arr = np.asarray(value)
    if arr.dtype != bool or arr.size == 0:
        names = f" or one of {list(allowed)}" if allowed else ""
        raise ValueError(f"{name} = {value!r} is not allowed; it must be True/False (or a bool array){names}")
    return arr


@dataclass(frozen=True)
class AntagonistFlatness:
    """The MIMO flatness controller with its options fixed (oracle or nominal knowledge).

    ``knowledge="oracle"``: each call uses the plant's current parameters passed to it;
    ``"nominal"``: the ``params`` and ``joint`` given here, whatever the plant has (e.g. blind to
    a heavier link). ``acceleration``: ``"measured"`` (the plant's theta'', default) or ``"model"``
    (J17). ``acceleration`` (True = measured) and ``priority`` (the angle-first rule) may also be
    bool arrays of the batch shape, so that one batch can hold plants under different options.
    """

    params: PMAParams = PMAParams()
    joint: ant.AntagonistParams = ant.AntagonistParams()
    knowledge: str = "oracle"
    acceleration: Any = "measured"
    output: str = "sigma"
    valve: str = "physical"
    u_max: float = 5.0
    lam: float = 25.0
    lam2: float = 25.0
    priority: Any = True

    def __post_init__(self) -> None:
        _choice("knowledge", self.knowledge, KNOWLEDGE)
        _choice("output", self.output, ant.OUTPUTS)
        _choice("valve", self.valve, tuple(VALVE_INVERSES))
        for name in ("u_max", "lam", "lam2"):
            check_positive(name, getattr(self, name))
        _flags("acceleration", self.acceleration, "measured", ACCELERATIONS)
        _flags("priority", self.priority)

    def __call__(self, state: tuple, theta_dd: Any, theta_ref: tuple, y2_ref: tuple,
                 params: PMAParams | None = None,
                 joint: ant.AntagonistParams | None = None) -> tuple[Any, Any]:
        """Voltages (u1, u2) for ``state = (theta, omega, p1, p2)``; ``params``/``joint`` are the
        plant's (used by the oracle); ``theta_dd`` the measured acceleration."""
        if self.knowledge == "oracle" and (params is None or joint is None):
            raise ValueError("knowledge='oracle' needs the plant's params and joint at each call")
        par = params if self.knowledge == "oracle" else self.params
        jnt = joint if self.knowledge == "oracle" else self.joint
        measured = _flags("acceleration", self.acceleration, "measured", ACCELERATIONS)
        if not np.all(measured):
            model = ant.slip_acceleration(*state, par, jnt)
            theta_dd = np.where(measured, theta_dd, model)
        return antagonist_voltages(*state, theta_ref, y2_ref, par, jnt, theta_dd, self.output, self.valve,
                                   self.u_max, self.lam, self.lam2, _flags("priority", self.priority))
