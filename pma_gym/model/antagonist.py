"""The antagonistic joint: two muscles with the physical force law pulling on a pulley (docs/model.md 11).

State ``(theta, omega, p1, p2)``: link angle from hanging down [rad], its rate [rad/s] and the two
absolute muscle pressures [Pa]; each an array of any common batch shape. theta > 0 shortens
muscle 1 (the flexor) and stretches muscle 2 (the extensor). Inputs are the two valve mass flows
(or voltages through the product's valves). Every single-muscle quantity (volume, pressure rate,
force law, elastic force, valves, the Karnopp rule) comes from the one-muscle model; this module
adds only the pair's geometry, the joint's motion and the flatness algebra of the pair. No
function branches on values (``ops.where`` only), so an array backend other than numpy could be
built from the same definitions. Equation labels (J1 ...) are those of docs/model.md 11.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from pma_gym.model import ops
from pma_gym.model.friction import below_thresholds
from pma_gym.model.integrators import rk4_step
from pma_gym.model.muscle import (
    elastic_force,
    muscle_volume,
    muscle_volume_slope,
    physical_muscle_force,
    physical_muscle_force_dz,
    pressure_rate,
)
from pma_gym.model.valve import VALVES
from pma_gym.params import PMAParams

#: the co-contraction flat outputs: the pressure sum p1 + p2 (default) or the stiffness S (J11)
OUTPUTS = ("sigma", "stiffness")
#: the joint's friction laws: viscous b*omega only, or Karnopp stick-slip on top (J9)
JOINT_FRICTIONS = ("viscous", "karnopp")

# field -> (lower bound, lower inclusive?, unit); every field is finite and below +inf
_RANGES: dict[str, tuple[float, bool, str]] = {
    "r": (0.0, False, "m"),
    "z_n": (0.0, False, "m"),
    "m": (0.0, False, "kg"),
    "l_c": (0.0, True, "m"),
    "J": (0.0, False, "kg m^2"),
    "b": (0.0, True, "N m s/rad"),
    "omega_thr": (0.0, True, "rad/s"),
    "tau_thr": (0.0, True, "N m"),
}


@dataclass(frozen=True)
class AntagonistParams:
    """The pair's geometry and link, beside the muscles' ``PMAParams`` (docs/model.md 11.1).

    Defaults: pulley r = 12 mm; both muscles 0.125 m long at theta = 0 (inside the physical law's
    branch (h/sqrt(3), z_max]); a uniform 0.2 m link of 0.15 kg about its end, J = m (2 l_c)^2 / 3;
    b = 2 C r^2, the muscles' viscous C = 20 kg/s seen at the joint; Karnopp thresholds
    zdot_thr / r and F_thr * r of Table 4.1. Fields may be arrays of a common batch shape.
    Construction raises ``ValueError`` naming the field, the value and the allowed range.
    """

    r: Any = 0.012  # pulley radius, m
    z_n: Any = 0.125  # muscle length at theta = 0, m
    m: Any = 0.15  # link mass, kg
    l_c: Any = 0.10  # pivot to centre of mass, m
    J: Any = 0.15 * 0.2**2 / 3  # link inertia about the pivot, kg m^2
    b: Any = 2 * 20.0 * 0.012**2  # joint viscous friction, N m s/rad
    omega_thr: Any = 1e-4 / 0.012  # Karnopp rate threshold, rad/s
    tau_thr: Any = 0.5 * 0.012  # Karnopp torque threshold, N m

    def __post_init__(self) -> None:
        for name, (lo, lo_inc, unit) in _RANGES.items():
            given = getattr(self, name)
            arr = np.asarray(given)
            if arr.dtype.kind not in "iuf" or arr.size == 0:
                raise ValueError(f"AntagonistParams.{name} = {given!r} is not a number (or a non-empty "
                                 f"array of numbers); allowed {'[' if lo_inc else '('}{lo:g}, inf) {unit}")
            value = arr.astype(float)
            ok = np.isfinite(value) & ((value >= lo) if lo_inc else (value > lo))
            if not np.all(ok):
                raise ValueError(f"AntagonistParams.{name} = {given!r} is outside the allowed range "
                                 f"{'[' if lo_inc else '('}{lo:g}, inf) {unit}")
            if isinstance(given, (list, tuple)):
                object.__setattr__(self, name, value)

    def with_changes(self, **changes: Any) -> AntagonistParams:
        """A new, validated parameter set with some fields replaced."""
        unknown = sorted(set(changes) - set(_RANGES))
        if unknown:
            raise ValueError(f"unknown AntagonistParams field(s) {unknown}; "
                             f"valid names are {sorted(_RANGES)}")
        return AntagonistParams(**{**{f.name: getattr(self, f.name) for f in fields(self)}, **changes})


#: the link and pulley parameters by name, in the order of their fields
JOINT_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(AntagonistParams))


def angle_range(params: PMAParams, joint: AntagonistParams) -> tuple[Any, Any]:
    """Angles keeping both muscles on the physical law's branch: |theta| < (z_max - z_n)/r, and both
    longer than h/sqrt(3) (docs/model.md 11.1), rad."""
    short = (joint.z_n - params.h / math.sqrt(3.0)) / joint.r
    long_ = (params.z_max - joint.z_n) / joint.r
    lim = np.minimum(short, long_)
    return -lim, lim


# --- geometry, pulls and torques (J1, J4-J7) -----------------------------------------------------


def muscle_lengths(theta: Any, omega: Any, joint: AntagonistParams) -> tuple[Any, Any, Any, Any]:
    """(z1, z2, z1', z2') = (z_n - r theta, z_n + r theta, -r omega, +r omega) (J1), m and m/s."""
    return joint.z_n - joint.r * theta, joint.z_n + joint.r * theta, -joint.r * omega, joint.r * omega


def pull_area(z: Any, params: PMAParams) -> Any:
    """A(z) = -dV/dz = a10 z^2 - a8 (J4), m^2: dT/dp of the physical law, > 0 above h/sqrt(3)."""
    return -muscle_volume_slope(z, params)


def tendon_pulls(p1: Any, p2: Any, theta: Any, params: PMAParams,
                 joint: AntagonistParams) -> tuple[Any, Any, Any, Any]:
    """(T1, T2, slack1, slack2): each muscle's pull (p - p0) A(z) + K z (J5), N, clamped at zero.

    A muscle cannot push: a pull the law gives below zero is a slack tendon, held at zero and
    flagged (slack_i true there).
    """
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)
    t1 = physical_muscle_force(p1, z1, params) + elastic_force(z1, params)
    t2 = physical_muscle_force(p2, z2, params) + elastic_force(z2, params)
    return np.maximum(t1, 0.0), np.maximum(t2, 0.0), t1 < 0.0, t2 < 0.0


def muscle_stiffness(p: Any, z: Any, params: PMAParams) -> Any:
    """k = dT/dz at fixed pressure = 2 a10 z (p - p0) + K (J6), N/m."""
    return physical_muscle_force_dz(p, z, params) + params.K


def gravity_torque(theta: Any, params: PMAParams, joint: AntagonistParams) -> Any:
    """m g l_c sin(theta), N m: the link's weight about the pivot (J7)."""
    return joint.m * params.g * joint.l_c * np.sin(theta)


def muscle_torque(theta: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams) -> Any:
    """tau = r (T1 - T2) (J7) with the slack clamp of (J5), N m."""
    t1, t2, _, _ = tendon_pulls(p1, p2, theta, params, joint)
    return joint.r * (t1 - t2)


def net_torque(theta: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams) -> Any:
    """tau - m g l_c sin(theta), N m: what the Karnopp test (J9) compares with tau_thr."""
    return muscle_torque(theta, p1, p2, params, joint) - gravity_torque(theta, params, joint)


def slip_acceleration(theta: Any, omega: Any, p1: Any, p2: Any, params: PMAParams,
                      joint: AntagonistParams) -> Any:
    """omega' = (tau - m g l_c sin(theta) - b omega) / J (J7), rad/s^2: the one place it is written."""
    return (net_torque(theta, p1, p2, params, joint) - joint.b * omega) / joint.J


# --- stiffness (J6, J11 and the gas spring) -------------------------------------------------------


def pressure_stiffness(theta: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams) -> Any:
    """S = -dtau/dtheta at fixed pressures = r^2 (k1 + k2) (J11), N m/rad (flat output (b))."""
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)
    return joint.r**2 * (muscle_stiffness(p1, z1, params) + muscle_stiffness(p2, z2, params))


def gas_spring_stiffness(theta: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams) -> Any:
    """r^2 sum(chi p_i A_i^2 / V_i), N m/rad: what the trapped gas adds with both valves closed."""
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)

    def one(p: Any, z: Any) -> Any:
        return params.chi * p * pull_area(z, params) ** 2 / muscle_volume(z, params)

    return joint.r**2 * (one(p1, z1) + one(p2, z2))


def closed_valve_stiffness(theta: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams) -> Any:
    """-dtau/dtheta with both valves closed (each muscle's gas p V^chi = const): S plus the gas
    spring, N m/rad; times omega it is the bracket of f1 in (J12)."""
    material = pressure_stiffness(theta, p1, p2, params, joint)
    return material + gas_spring_stiffness(theta, p1, p2, params, joint)


# --- the plant: state derivative and the 1 ms step (J7-J10) --------------------------------------


def joint_stuck(theta: Any, omega: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams,
                friction: str = "viscous") -> Any:
    """Whether the joint sticks (J9): Karnopp |omega| < omega_thr and |tau - m g l_c sin| < tau_thr."""
    if friction not in JOINT_FRICTIONS:
        raise ValueError(f"friction = {friction!r} is not allowed; valid values are {list(JOINT_FRICTIONS)}")
    if friction == "viscous":  # an option, not a value: no stick phase at all
        return np.zeros(np.broadcast(theta, omega, p1, p2).shape, dtype=bool)
    return below_thresholds(omega, net_torque(theta, p1, p2, params, joint), joint.omega_thr, joint.tau_thr)


def state_derivative(theta: Any, omega: Any, p1: Any, p2: Any, w1: Any, w2: Any, params: PMAParams,
                     joint: AntagonistParams, stuck: Any = False) -> tuple[Any, Any, Any, Any]:
    """(theta', omega', p1', p2') under mass flows w1, w2 [kg/s] (J7, J8; stick phase J9).

    The pressures follow the product's polytropic pressure equation (thesis 4.6) with z_i' from
    (J1); in stick the angle is held (omega = omega' = 0) and only the pressures evolve.
    """
    moving = np.logical_not(stuck)
    v = ops.where(moving, omega, 0.0)
    z1, z2, dz1, dz2 = muscle_lengths(theta, v, joint)
    acc = ops.where(moving, slip_acceleration(theta, v, p1, p2, params, joint), 0.0)
    return v, acc, pressure_rate(p1, z1, dz1, w1, params), pressure_rate(p2, z2, dz2, w2, params)


def plant_acceleration(theta: Any, omega: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams,
                       friction: str = "viscous") -> Any:
    """The plant's own theta'' at the state, zero in stick: what a "measured" controller reads."""
    stuck = joint_stuck(theta, omega, p1, p2, params, joint, friction)
    return ops.where(stuck, 0.0, slip_acceleration(theta, omega, p1, p2, params, joint))


def step(theta: Any, omega: Any, p1: Any, p2: Any, u1: Any, u2: Any, params: PMAParams,
         joint: AntagonistParams, valve: str | Callable = "physical", friction: str = "viscous",
         dt: float = 1e-3, substeps: int = 1) -> tuple[Any, Any, Any, Any]:
    """Advance the state by ``dt`` with the voltages u1, u2 [V] held, one RK4 step per sub-step.

    As the one-muscle plant does it: the Karnopp mode is decided at the start of each (sub-)step
    and held through it, with the rate zeroed in stick; each muscle's mass flow comes from the
    product's valve (``"thesis"`` or ``"physical"``, ``pma_gym.model.valve.VALVES``) (J10).
    """
    flow = VALVES[valve] if isinstance(valve, str) else valve
    h = dt / substeps
    shape = np.broadcast(theta, omega, p1, p2, u1, u2).shape
    u = np.stack([np.broadcast_to(u1, shape), np.broadcast_to(u2, shape)])  # both valves in one call
    for _ in range(substeps):
        stuck = joint_stuck(theta, omega, p1, p2, params, joint, friction)
        omega = np.where(stuck, 0.0, omega)

        def f(y: tuple, s: Any = stuck) -> tuple:
            th, om, q1, q2 = y
            w = flow(u, np.stack([np.broadcast_to(q1, shape), np.broadcast_to(q2, shape)]), params)
            return state_derivative(th, om, q1, q2, w[0], w[1], params, joint, s)

        theta, omega, p1, p2 = rk4_step(f, (theta, omega, p1, p2), h)
    return theta, omega, p1, p2


def closed_gas_pressure(p: Any, z: Any, z_new: Any, params: PMAParams) -> Any:
    """The pressure a closed muscle reaches when its length goes from z to z_new: p V^chi = const."""
    return p * (muscle_volume(z, params) / muscle_volume(z_new, params)) ** params.chi


# --- flat outputs, their derivatives, the decoupling matrix (J11-J15) -----------------------------


def _check_output(output: str) -> None:
    if output not in OUTPUTS:
        raise ValueError(f"output = {output!r} is not allowed; valid values are {list(OUTPUTS)}")


def co_contraction(theta: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams,
                   output: str = "sigma") -> Any:
    """The second flat output y2: sigma = p1 + p2 [Pa] (a) or S (J11) [N m/rad] (b)."""
    _check_output(output)
    if output == "sigma":
        return p1 + p2
    return pressure_stiffness(theta, p1, p2, params, joint)


def decoupling_matrix(theta: Any, params: PMAParams, joint: AntagonistParams,
                      output: str = "sigma") -> tuple[Any, Any, Any, Any]:
    """(d11, d12, d21, d22) of D (J15): (theta''', y2') = f + D (w1, w2); depends on theta only."""
    _check_output(output)
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)
    v1, v2 = muscle_volume(z1, params), muscle_volume(z2, params)
    k = joint.r * params.a7 / joint.J
    d11, d12 = k * pull_area(z1, params) / v1, -k * pull_area(z2, params) / v2
    if output == "sigma":
        return d11, d12, params.a7 / v1, params.a7 / v2
    s = 2.0 * params.a10 * joint.r**2 * params.a7
    return d11, d12, s * z1 / v1, s * z2 / v2


def drift(theta: Any, omega: Any, theta_dd: Any, p1: Any, p2: Any, params: PMAParams, joint: AntagonistParams,
          output: str = "sigma") -> tuple[Any, Any]:
    """(f1, f2): theta''' and y2' at zero mass flow (J12-J14), given theta'' (the plant's or a model's)."""
    _check_output(output)
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)
    a1_, a2_ = pull_area(z1, params), pull_area(z2, params)
    v1, v2 = muscle_volume(z1, params), muscle_volume(z2, params)
    bracket = closed_valve_stiffness(theta, p1, p2, params, joint)  # r^2 (chi p A^2/V + k) summed
    gravity_slope = joint.m * params.g * joint.l_c * np.cos(theta)
    f1 = -(bracket * omega + gravity_slope * omega + joint.b * theta_dd) / joint.J
    gas1, gas2 = p1 * a1_ / v1, p2 * a2_ / v2
    if output == "sigma":
        return f1, params.chi * joint.r * omega * (gas2 - gas1)
    f2 = 2.0 * params.a10 * joint.r**3 * omega * ((p2 - p1) + params.chi * (z2 * gas2 - z1 * gas1))
    return f1, f2


def output_rates(theta: Any, omega: Any, theta_dd: Any, p1: Any, p2: Any, w1: Any, w2: Any, params: PMAParams,
                 joint: AntagonistParams, output: str = "sigma") -> tuple[Any, Any]:
    """(theta''', y2') = f + D w (J12-J15) at mass flows w1, w2 [kg/s]."""
    f1, f2 = drift(theta, omega, theta_dd, p1, p2, params, joint, output)
    d11, d12, d21, d22 = decoupling_matrix(theta, params, joint, output)
    return f1 + d11 * w1 + d12 * w2, f2 + d21 * w1 + d22 * w2


def decoupling_determinant(theta: Any, params: PMAParams, joint: AntagonistParams,
                           output: str = "sigma") -> Any:
    """det D (J15): r a7^2 (A1 + A2)/(J V1 V2) for (a); > 0 wherever one muscle is above h/sqrt(3)."""
    d11, d12, d21, d22 = decoupling_matrix(theta, params, joint, output)
    return d11 * d22 - d12 * d21


def valve_gain(direction: Any, p: Any, params: PMAParams, valve: str | Callable = "physical") -> Any:
    """G = dmdot/du [kg/(s V)] at pressure p on the side ``direction`` (+1 charging, -1 venting) (J10).

    Both valves are linear in |u| on each side of zero, so G = mdot(direction * 1 V, p) / direction:
    the thesis valve's a1 sqrt(B(p)) (negative above ps); the physical valve's c ps Psi(p/ps) when
    charging, c p Psi(p0/p) when venting (negative where the gas would flow the other way).
    """
    flow = VALVES[valve] if isinstance(valve, str) else valve
    return flow(direction * 1.0, p, params) / direction


def voltage_decoupling_matrix(theta: Any, p1: Any, p2: Any, directions: tuple[Any, Any], params: PMAParams,
                              joint: AntagonistParams, valve: str | Callable = "physical",
                              output: str = "sigma") -> tuple[Any, Any, Any, Any]:
    """D_u = D diag(G1(p1), G2(p2)) (J21) for the valve sides ``directions`` = (+-1, +-1): singular
    exactly where a valve's gain vanishes (thesis valve at ps; physical valve charging at ps or
    venting at p0)."""
    d11, d12, d21, d22 = decoupling_matrix(theta, params, joint, output)
    g1, g2 = valve_gain(directions[0], p1, params, valve), valve_gain(directions[1], p2, params, valve)
    return d11 * g1, d12 * g2, d21 * g1, d22 * g2


# --- the flat parametrisation, torque authority, standing error (J16, J22, J23) ------------------


def flat_pressures(theta: Any, theta_d1: Any, theta_d2: Any, y2: Any, params: PMAParams,
                   joint: AntagonistParams, output: str = "sigma") -> tuple[Any, Any]:
    """Absolute pressures (p1, p2) [Pa] from theta, theta', theta'' and y2 (J16).

    A1 g1 - A2 g2 = (J theta'' + b theta' + m g l_c sin theta)/r - K (z1 - z2) with g_i = p_i - p0,
    and g1 + g2 = sigma - 2 p0 (a) or z1 g1 + z2 g2 = (S/r^2 - 2K)/(2 a10) (b); determinants
    A1 + A2 and z2 A1 + z1 A2, both positive on the branch.
    """
    _check_output(output)
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)
    a1_, a2_ = pull_area(z1, params), pull_area(z2, params)
    torque = joint.J * theta_d2 + joint.b * theta_d1 + gravity_torque(theta, params, joint)
    rhs = torque / joint.r - params.K * (z1 - z2)
    if output == "sigma":
        s = y2 - 2.0 * params.p0
        g1 = (rhs + a2_ * s) / (a1_ + a2_)
        return g1 + params.p0, s - g1 + params.p0
    q = (y2 / joint.r**2 - 2.0 * params.K) / (2.0 * params.a10)
    det = z2 * a1_ + z1 * a2_
    return (rhs * z2 + a2_ * q) / det + params.p0, (a1_ * q - z1 * rhs) / det + params.p0


def stiffness_for_sigma(theta: Any, sigma: Any, params: PMAParams,
                        joint: AntagonistParams) -> tuple[Any, Any]:
    """(S, dS/dsigma) at rest at theta for the pressure sum sigma: the static map of a stiffness
    command to a pressure sum (docs/model.md 11.5); S is affine in sigma at fixed theta."""
    zero = 0.0 * theta
    p1, p2 = flat_pressures(theta, zero, zero, sigma, params, joint)
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)
    a1_, a2_ = pull_area(z1, params), pull_area(z2, params)
    slope = 2.0 * params.a10 * joint.r**2 * (z1 * a2_ + z2 * a1_) / (a1_ + a2_)
    return pressure_stiffness(theta, p1, p2, params, joint), slope


def sigma_for_stiffness(theta: Any, stiffness: Any, params: PMAParams, joint: AntagonistParams) -> Any:
    """The pressure sum [Pa] that gives the stiffness S [N m/rad] at rest at theta: a stiffness
    command mapped to output (a) through (J11) and (J16), exact because S is affine in sigma."""
    s0, slope = stiffness_for_sigma(theta, 2.0 * params.p0 + 0.0 * stiffness, params, joint)
    return 2.0 * params.p0 + (stiffness - s0) / slope


def torque_authority(theta: Any, sigma: Any, params: PMAParams, joint: AntagonistParams) -> tuple[Any, Any]:
    """(tau_min, tau_max) [N m] the muscles can hold at theta with pressures in [p0, ps] and sum sigma (J22).

    With g_s = ps - p0 and s = sigma - 2 p0: max(0, s - g_s) <= g1 <= min(g_s, s) and
    tau = r ((A1 + A2) g1 - A2 s + K (z1 - z2)); where no g1 is feasible (s outside [0, 2 g_s])
    both ends are the torque at the nearest feasible s.
    """
    gs = params.ps - params.p0
    s = ops.clip(sigma - 2.0 * params.p0, 0.0, 2.0 * gs)
    z1, z2, _, _ = muscle_lengths(theta, 0.0, joint)
    a1_, a2_ = pull_area(z1, params), pull_area(z2, params)

    def tau(g1: Any) -> Any:
        return joint.r * ((a1_ + a2_) * g1 - a2_ * s + params.K * (z1 - z2))

    return tau(np.maximum(0.0, s - gs)), tau(np.minimum(gs, s))


def standing_error(theta_d: Any, dm: Any, params: PMAParams, joint_hat: AntagonistParams, lam: float = 25.0,
                   iterations: int = 40) -> Any:
    """Standing angle error theta - theta_d [rad] of the controller with the model theta'' when the
    link is dm [kg] heavier than it believes (J23).

    At rest nu1 = f1 gives e = -(3 lam - b/J) dm g l_c sin(theta)/(J lam^3) at the reached angle
    theta = theta_d + e; solved by fixed-point iteration (a contraction: the factor is about 0.07
    for +30 % mass), a fixed number of times so that no value decides a branch.
    """
    gain = -(3.0 * lam - joint_hat.b / joint_hat.J) * dm * params.g * joint_hat.l_c / (joint_hat.J * lam**3)
    e = 0.0 * theta_d
    for _ in range(iterations):
        e = gain * np.sin(theta_d + e)
    return e
