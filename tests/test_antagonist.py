"""The antagonistic joint and its MIMO flatness controller against hand-derived facts, finite
differences of the plant, an independent integrator (scipy) and the reference figures of an
independent prototype (docs/model.md 11.6)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from baselines.antagonist import AntagonistFlatness, antagonist_voltages
from pma_gym.antagonist_runs import BAR, figures, simulate, spec_runs
from pma_gym.model import antagonist as ant
from pma_gym.params import PMAParams

P = PMAParams()
J = ant.AntagonistParams()
RNG = np.random.default_rng(3)


def random_states(n: int = 16) -> tuple:
    theta = RNG.uniform(-1.2, 1.2, n)
    omega = RNG.uniform(-3.0, 3.0, n)
    p1, p2 = (P.p0 + RNG.uniform(0.1, 1.9, n) * BAR for _ in range(2))
    return theta, omega, p1, p2


# --- parameters ----------------------------------------------------------------------------------


def test_default_joint_parameters_are_the_stated_ones():
    assert J.J == pytest.approx(0.15 * 0.2**2 / 3, rel=1e-12)  # uniform 0.2 m link about its end
    assert J.b == pytest.approx(2 * P.C * J.r**2, rel=1e-12)
    assert J.omega_thr == pytest.approx(P.zdot_thr / J.r) and J.tau_thr == pytest.approx(P.F_thr * J.r)
    lo, hi = ant.angle_range(P, J)
    assert hi == pytest.approx((P.z_max - J.z_n) / J.r) and lo == -hi  # 1.5 rad


@pytest.mark.parametrize("field,value", [("r", 0.0), ("m", -1.0), ("J", math.nan), ("b", "x"),
                                         ("tau_thr", -1e-3)])
def test_bad_joint_parameter_is_named(field, value):
    with pytest.raises(ValueError, match=f"AntagonistParams.{field} = "):
        ant.AntagonistParams(**{field: value})
    with pytest.raises(ValueError, match="unknown AntagonistParams field"):
        J.with_changes(mass=1.0)


# --- pulls, slack, stiffness -------------------------------------------------------------------


def test_slack_tendon_is_clamped_and_flagged():
    # muscle 1 below ambient: (p - p0) A + K z = -0.5 bar * A(0.125) + 40 * 0.125 < 0 by hand
    p1, p2 = np.array([P.p0 - 0.5 * BAR, P.p0 + BAR]), np.array([P.p0 + BAR, P.p0 + BAR])
    area = P.a10 * 0.125**2 - P.a8
    assert -0.5 * BAR * area + P.K * 0.125 < 0
    t1, t2, s1, s2 = ant.tendon_pulls(p1, p2, 0.0, P, J)
    assert t1[0] == 0.0 and s1.tolist() == [True, False] and not s2.any()
    assert t1[1] == pytest.approx(BAR * area + P.K * 0.125, rel=1e-12)
    assert ant.muscle_torque(0.0, p1, p2, P, J)[0] == pytest.approx(-J.r * t2[0], rel=1e-12)


@pytest.mark.parametrize("p_bar, s_spec, closed_spec",
                         [(0.2, 0.042, 0.233), (0.8, 0.135, 0.419), (2.0, 0.320, 0.793)])
def test_stiffness_at_zero_angle(p_bar, s_spec, closed_spec):
    p = P.p0 + p_bar * BAR
    zn = J.z_n
    area, vol = P.a10 * zn**2 - P.a8, P.a8 * zn - P.a9 * zn**3
    s_hand = 2 * J.r**2 * (2 * P.a10 * zn * p_bar * BAR + P.K)
    gas_hand = 2 * J.r**2 * P.chi * p * area**2 / vol
    assert ant.pressure_stiffness(0.0, p, p, P, J) == pytest.approx(s_hand, rel=1e-9)
    assert ant.gas_spring_stiffness(0.0, p, p, P, J) == pytest.approx(gas_hand, rel=1e-9)
    assert ant.closed_valve_stiffness(0.0, p, p, P, J) == pytest.approx(s_hand + gas_hand, rel=1e-9)
    assert s_hand == pytest.approx(s_spec, abs=6e-4)  # the prototype's figures, 3 digits
    assert s_hand + gas_hand == pytest.approx(closed_spec, abs=6e-4)


def test_stiffnesses_are_the_torque_slopes():
    theta, _, p1, p2 = random_states()
    h = 1e-6

    def torque_fixed(d):  # constant pressures
        return ant.muscle_torque(theta + d, p1, p2, P, J)

    def torque_closed(d):  # closed valves: each gas p V^chi = const
        z1, z2, _, _ = ant.muscle_lengths(theta, 0.0, J)
        y1, y2, _, _ = ant.muscle_lengths(theta + d, 0.0, J)
        return ant.muscle_torque(theta + d, ant.closed_gas_pressure(p1, z1, y1, P),
                                 ant.closed_gas_pressure(p2, z2, y2, P), P, J)

    fd_s = -(torque_fixed(h) - torque_fixed(-h)) / (2 * h)
    fd_c = -(torque_closed(h) - torque_closed(-h)) / (2 * h)
    np.testing.assert_allclose(ant.pressure_stiffness(theta, p1, p2, P, J), fd_s, rtol=1e-6)
    np.testing.assert_allclose(ant.closed_valve_stiffness(theta, p1, p2, P, J), fd_c, rtol=1e-6)


# --- flat outputs, D, the flat parametrisation, the limits ---------------------------------------


@pytest.mark.parametrize("output", ["sigma", "stiffness"])
def test_output_derivatives_against_finite_differences(output):
    theta, omega, p1, p2 = random_states()
    w1, w2 = RNG.uniform(-3e-4, 3e-4, (2, theta.size))

    def along(s):  # the state moved by s seconds along the plant's own derivative
        d = ant.state_derivative(theta, omega, p1, p2, w1, w2, P, J)
        return tuple(x + s * dx for x, dx in zip((theta, omega, p1, p2), d, strict=True))

    def acc(s):
        return ant.slip_acceleration(*along(s), P, J)

    def y2(s):
        x = along(s)
        return ant.co_contraction(x[0], x[2], x[3], P, J, output)

    h = 1e-6
    jerk_fd = (acc(-2 * h) - 8 * acc(-h) + 8 * acc(h) - acc(2 * h)) / (12 * h)  # fourth order
    y2_fd = (y2(-2 * h) - 8 * y2(-h) + 8 * y2(h) - y2(2 * h)) / (12 * h)
    jerk, rate = ant.output_rates(theta, omega, acc(0.0), p1, p2, w1, w2, P, J, output)
    np.testing.assert_allclose(jerk, jerk_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(jerk_fd)))
    np.testing.assert_allclose(rate, y2_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(y2_fd)))


def test_decoupling_determinant_hand_formula_and_regular_on_the_branch():
    theta = np.linspace(-1.45, 1.45, 59)
    z1, z2 = J.z_n - J.r * theta, J.z_n + J.r * theta
    a1, a2 = P.a10 * z1**2 - P.a8, P.a10 * z2**2 - P.a8
    v1, v2 = P.a8 * z1 - P.a9 * z1**3, P.a8 * z2 - P.a9 * z2**3
    det_a = J.r * P.a7**2 * (a1 + a2) / (J.J * v1 * v2)
    det_b = 2 * P.a10 * J.r**3 * P.a7**2 * (z2 * a1 + z1 * a2) / (J.J * v1 * v2)
    np.testing.assert_allclose(ant.decoupling_determinant(theta, P, J), det_a, rtol=1e-12)
    np.testing.assert_allclose(ant.decoupling_determinant(theta, P, J, "stiffness"), det_b, rtol=1e-12)
    assert np.all(det_a > 0) and np.all(det_b > 0)
    assert ant.decoupling_determinant(0.0, P, J) == pytest.approx(5.30e17, rel=2e-3)
    assert ant.decoupling_determinant(0.0, P, J, "stiffness") == pytest.approx(4.09e11, rel=2e-3)


@pytest.mark.parametrize("output", ["sigma", "stiffness"])
def test_flat_pressures_give_the_prescribed_motion_and_output(output):
    theta, omega, _, _ = random_states()
    theta_dd = RNG.uniform(-20, 20, theta.size)
    y2 = 2 * P.p0 + 1.6 * BAR if output == "sigma" else 0.13
    p1, p2 = ant.flat_pressures(theta, omega, theta_dd, y2, P, J, output)
    acc = ant.slip_acceleration(theta, omega, p1, p2, P, J)
    np.testing.assert_allclose(acc, theta_dd, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ant.co_contraction(theta, p1, p2, P, J, output), y2, rtol=1e-12)


def test_torque_authority_and_standing_error_are_the_stated_ones():
    gs = P.ps - P.p0  # largest at p_bar = (ps - p0)/2: +-r A(z_n) g_s at theta = 0 by hand
    lo, hi = ant.torque_authority(0.0, 2 * P.p0 + gs, P, J)
    assert hi == pytest.approx(J.r * (P.a10 * J.z_n**2 - P.a8) * gs, rel=1e-12) and lo == pytest.approx(-hi)
    assert hi == pytest.approx(0.41, abs=5e-3)
    lo, hi = ant.torque_authority(0.0, 2 * (P.p0 + 0.8 * BAR), P, J)
    assert hi == pytest.approx(0.33, abs=5e-3) and lo == pytest.approx(-hi)
    assert ant.standing_error(0.8, 0.3 * J.m, P, J) == pytest.approx(-68.1e-3, rel=2e-3)


# --- open loop, both valves closed ----------------------------------------------------------------


def closed_valve_trajectories(t_eval):
    """From rest at 0.5 rad, p_bar 0.8 bar g: displaced by 0.05 rad keeping each gas (column 0)
    and at unchanged pressures (column 1); scipy's DOP853 as the independent integrator."""
    p1, p2 = ant.flat_pressures(0.5, 0.0, 0.0, 2 * (P.p0 + 0.8 * BAR), P, J)
    z1, z2, _, _ = ant.muscle_lengths(0.5, 0.0, J)
    y1, y2, _, _ = ant.muscle_lengths(0.55, 0.0, J)
    q1 = np.array([ant.closed_gas_pressure(p1, z1, y1, P), p1])
    q2 = np.array([ant.closed_gas_pressure(p2, z2, y2, P), p2])
    x0 = np.concatenate([[0.55, 0.55], [0.0, 0.0], q1, q2])

    def f(_t, x):
        return np.concatenate(ant.state_derivative(*x.reshape(4, 2), 0.0, 0.0, P, J))

    scale = np.array([1e-12] * 4 + [1e-6] * 4)
    sol = solve_ivp(f, (0.0, t_eval[-1]), x0, "DOP853", t_eval=t_eval, rtol=1e-10, atol=scale)
    return sol.y.reshape(4, 2, -1), (p1, p2, z1, z2)


def test_closed_valves_return_to_the_equilibrium_or_settle_at_a_new_one():
    t = np.array([0.5, 3.0, 10.0, 20.0])
    x, (p1, p2, _, _) = closed_valve_trajectories(t)
    dev = x[0, 0] - 0.5
    assert abs(dev[-1]) < 1e-6  # the pair is stable with closed valves
    assert dev[0] == pytest.approx(-9.2e-3, rel=0.02) and dev[1] == pytest.approx(6.1e-4, rel=0.02)
    assert abs(dev[2]) < 1e-7

    def holding(theta):  # gas masses of the displaced state, at rest at theta: net torque zero
        y1, y2, _, _ = ant.muscle_lengths(theta, 0.0, J)
        y1s, y2s, _, _ = ant.muscle_lengths(0.55, 0.0, J)  # the unchanged pressures sit at 0.55 rad
        q1 = ant.closed_gas_pressure(p1, y1s, y1, P)
        q2 = ant.closed_gas_pressure(p2, y2s, y2, P)
        return ant.net_torque(theta, q1, q2, P, J)

    new = brentq(holding, 0.3, 0.8, xtol=1e-14)
    assert x[0, 1, -1] == pytest.approx(new, abs=1e-6)
    assert new - 0.5 == pytest.approx(0.0267, abs=3e-4)


# --- the controller on the reference runs ----------------------------------------------------------


@pytest.fixture(scope="module")
def spec_batch():
    """One batch: step, sine, cocon, mass (measured theta''), mass (model theta''), the 0.15 s step
    and the 0.5 Hz sine at 1.6 bar g, each with and without the angle-first rule (sines 3 s long).
    The controller holds the nominal parameters, which are the plant's in every run but the mass
    runs: elsewhere it is the oracle."""
    runs = spec_runs()
    sine, high = (dataclasses.replace(runs[k], duration=3.0) for k in ("sine", "sine at 1.6 bar"))
    batch = [runs["step"], sine, runs["cocon"], runs["mass"], runs["mass"], runs["step 0.15 s"],
             runs["step 0.15 s"], high, high]
    measured = np.array([True, True, True, True, False, True, True, True, True])
    rule = np.array([True, True, True, True, True, True, False, True, False])
    ctrl = AntagonistFlatness(P, J, "nominal", acceleration=measured, priority=rule)
    trace = simulate(batch, ctrl, P, J)
    return trace, [figures(trace, i, P) for i in range(len(batch))]


def test_step_and_sine_track_to_hundredths_of_a_milliradian(spec_batch):
    _, fig = spec_batch
    assert fig[0]["rms"] <= 0.05 and fig[0]["max"] <= 0.15
    assert fig[1]["rms"] <= 0.05
    assert fig[0]["sat"] == 0.0 and fig[1]["sat"] == 0.0


def test_co_contraction_step_holds_the_pressure_sum(spec_batch):
    trace, fig = spec_batch
    assert fig[2]["y2_err"] <= 0.2  # percent of the commanded p1 + p2
    assert fig[2]["p1"][1] - fig[2]["p1"][0] > 1.0  # the co-contraction really moved (by 1 bar)


def test_heavier_link_measured_acceleration_recovers(spec_batch):
    trace, _ = spec_batch
    err = np.abs(trace.theta[:, 3] - trace.theta_ref[:, 3])
    assert err[(trace.t > 0.5) & (trace.t < 0.8)].max() > 1e-3  # the unannounced +30 % is felt
    assert err[trace.t >= 0.8].max() < 1e-3  # back within 1 mrad 0.3 s after the step


def test_heavier_link_model_acceleration_leaves_the_standing_error(spec_batch):
    trace, _ = spec_batch
    e = trace.theta[-1, 4] - 0.8
    lam, dm = 25.0, 0.3 * J.m  # (J23) at the reached angle, by hand
    hand = -(3 * lam - J.b / J.J) * dm * P.g * J.l_c * math.sin(0.8 + e) / (J.J * lam**3)
    assert e == pytest.approx(hand, rel=0.01)
    assert e == pytest.approx(-68.1e-3, rel=0.01)


def test_angle_first_rule_beats_no_rule_beyond_the_torque_authority(spec_batch):
    _, fig = spec_batch
    assert fig[5]["sat"] > 0  # the fast step does saturate a valve
    # the peak error, the limit scan's figure; the rule wins little (about 1 %): both valves
    # saturate at once most of the time, and the box [p0, ps] of both pressures binds
    assert fig[5]["max"] < fig[6]["max"]


def test_angle_first_rule_beats_no_rule_at_the_supply_pressure_edge(spec_batch):
    _, fig = spec_batch  # at 1.6 bar g the stretched muscle is pushed to ps: one valve saturates
    assert fig[7]["sat"] > 5 and fig[8]["sat"] > 5
    assert fig[7]["max"] < 0.8 * fig[8]["max"] and fig[7]["rms"] < 0.8 * fig[8]["rms"]


def test_one_plant_call_is_the_batch_call_on_scalars():
    theta, omega, p1, p2 = random_states(4)
    ref = (theta + 0.01, omega, 0 * theta, 0 * theta)
    y2 = (p1 + p2 + 1e4, 0 * theta)
    u1, u2 = antagonist_voltages(theta, omega, p1, p2, ref, y2, P, J)
    for i in range(4):
        v1, v2 = antagonist_voltages(theta[i], omega[i], p1[i], p2[i], tuple(r[i] for r in ref),
                                     tuple(r[i] for r in y2), P, J)
        assert np.shape(v1) == () and v1 == u1[i] and v2 == u2[i]


@pytest.mark.parametrize("kw,match", [({"knowledge": "psychic"}, "knowledge"), ({"output": "S"}, "output"),
                                      ({"acceleration": "guessed"}, "acceleration"),
                                      ({"u_max": -1.0}, "u_max"), ({"priority": "yes"}, "priority")])
def test_bad_controller_option_is_named(kw, match):
    with pytest.raises(ValueError, match=match):
        AntagonistFlatness(**kw)


def test_karnopp_stick_holds_the_angle_and_moves_only_the_pressures():
    # at rest with a net torque below tau_thr: stuck; with one above: slipping
    theta = np.array([0.5, 0.5])
    p1, p2 = ant.flat_pressures(theta, 0.0, 0.0, 2 * (P.p0 + 0.8 * BAR), P, J)
    p1 = p1 + np.array([0.5, 2.0]) * J.tau_thr / (J.r * (P.a10 * (J.z_n - J.r * 0.5) ** 2 - P.a8))
    omega = np.zeros(2)
    stuck = ant.joint_stuck(theta, omega, p1, p2, P, J, "karnopp")
    assert stuck.tolist() == [True, False]
    assert not ant.joint_stuck(theta, omega, p1, p2, P, J).any()  # viscous: never
    th, om, q1, _ = ant.step(theta, omega, p1, p2, 1.0, 0.0, P, J, friction="karnopp")
    assert th[0] == theta[0] and om[0] == 0.0 and q1[0] > p1[0]  # held; the pressure still rises
    assert th[1] > theta[1]


def test_a_stiffness_command_maps_to_the_pressure_sum_that_gives_it_at_rest():
    theta = np.array([-0.8, 0.0, 0.5, 1.1])
    sigma = ant.sigma_for_stiffness(theta, 0.2, P, J)
    p1, p2 = ant.flat_pressures(theta, 0.0, 0.0, sigma, P, J)
    np.testing.assert_allclose(ant.pressure_stiffness(theta, p1, p2, P, J), 0.2, rtol=1e-12)
    np.testing.assert_allclose(ant.slip_acceleration(theta, 0.0, p1, p2, P, J), 0.0, atol=1e-9)
    # at theta = 0 by hand: 2 r^2 (2 a10 z_n p_bar + K) = S
    p_bar = (0.2 / (2 * J.r**2) - P.K) / (2 * P.a10 * J.z_n)
    assert sigma[1] == pytest.approx(2 * (P.p0 + p_bar), rel=1e-12)


def test_stiffness_output_tracks_the_step_and_holds_s():
    trace = simulate([spec_runs()["step"]], AntagonistFlatness(output="stiffness"), P, J, output="stiffness")
    fig = figures(trace, 0, P)
    assert fig["rms"] <= 0.05 and fig["max"] <= 0.15
    s0 = 2 * J.r**2 * (2 * P.a10 * J.z_n * 0.8 * BAR + P.K)  # S at the start, by hand
    np.testing.assert_allclose(trace.y2_ref[:, 0], s0, rtol=1e-12)
    assert fig["y2_err"] < 0.1  # percent


def test_valve_gains_and_the_voltage_matrix_by_hand():
    p = 1.5e5  # charging: p/ps = 0.49 is choked; venting: p0/p = 0.68 is subsonic
    eta, rt = P.eta, P.R * P.T
    assert p / P.ps < (2 / (eta + 1)) ** (eta / (eta - 1)) < P.p0 / p
    g_in = P.c * P.ps * math.sqrt(eta / rt * (2 / (eta + 1)) ** ((eta + 1) / (eta - 1)))
    r = P.p0 / p
    g_out = P.c * p * math.sqrt(2 * eta / (rt * (eta - 1)) * (r ** (2 / eta) - r ** ((eta + 1) / eta)))
    assert ant.valve_gain(1.0, p, P) == pytest.approx(g_in, rel=1e-12)
    assert ant.valve_gain(-1.0, p, P) == pytest.approx(g_out, rel=1e-12)
    b = p ** (2 / eta) * (P.a2 - P.a3 * p)  # the thesis valve: a1 sqrt(B), the same both ways
    assert ant.valve_gain(-1.0, p, P, "thesis") == pytest.approx(P.a1 * math.sqrt(b), rel=1e-12)
    assert ant.valve_gain(1.0, P.ps, P) == 0.0 and ant.valve_gain(-1.0, P.p0, P) == 0.0  # singular there
    d11, d12, d21, d22 = ant.voltage_decoupling_matrix(0.3, p, p, (1.0, -1.0), P, J)
    det = ant.decoupling_determinant(0.3, P, J)
    assert d11 * d22 - d12 * d21 == pytest.approx(det * g_in * g_out, rel=1e-12)
