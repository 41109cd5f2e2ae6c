"""The flatness controller: the inverse is exact, and the thesis experiments behave as reported.

Closed-loop checks use the bounds the reproduction must hold, taken from the thesis' own
statements (docs/model.md section 3). Each 9 s run is simulated once per module and shared.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest

from baselines import FlatnessController, flatness_voltage, gains_from_poles
from baselines.flatness import model_acceleration, required_mass_flow, voltage_for_mass_flow
from pma_gym.envs import PMAJointEnv, PMALengthEnv
from pma_gym.metrics import summarize
from pma_gym.model.plant import Plant
from pma_gym.params import PMAParams
from pma_gym.references import Constant
from pma_gym.rollout import Trajectory, rollout
from pma_gym.scenarios import LENGTH_SINE, THESIS_SCENARIOS, Scenario

# ------------------------------------------------------------------ pure functions


def test_gains_from_poles_table_5_1():
    assert gains_from_poles((-25, -25, -25)) == (15625.0, 1875.0, 75.0)
    # (s+1)(s+2)(s+3) = s^3 + 6 s^2 + 11 s + 6
    assert gains_from_poles((-1, -2, -3)) == (6.0, 11.0, 6.0)
    # (s+2)(s^2 + 2 s + 2) = s^3 + 4 s^2 + 6 s + 4
    assert gains_from_poles((-2, -1 + 1j, -1 - 1j)) == pytest.approx((4.0, 6.0, 4.0))
    with pytest.raises(ValueError, match="negative real part"):
        gains_from_poles((-1, -2, 3))
    with pytest.raises(ValueError, match="conjugate"):
        gains_from_poles((-1, -1 + 1j, -2 - 1j))
    with pytest.raises(ValueError, match="three"):
        gains_from_poles((-1, -2))


@pytest.mark.parametrize("load", ["vertical", "joint"])
def test_third_derivative_equals_nu(load):
    """Applying U makes the plant's z''' (finite difference along its own flow) equal nu."""
    par = PMAParams(ms=0.75)
    plant = Plant(load=load, friction="viscous")
    p, z, zdot = 2.6e5, 0.066, 0.003
    zddot = float(plant.acceleration(p, z, zdot, par))
    ref = (0.064, 0.002, -0.01, 0.3)
    gains = gains_from_poles((-25, -25, -25))
    u = float(flatness_voltage(p, z, zdot, zddot, ref, par, gains, load))
    nu = ref[3] + gains[2] * (ref[2] - zddot) + gains[1] * (ref[1] - zdot) + gains[0] * (ref[0] - z)
    d = plant.derivative(p, z, zdot, u, par)
    h = 1e-7
    acc = [float(plant.acceleration(p + s * h * d[0], z + s * h * d[1], zdot + s * h * d[2], par))
           for s in (1, -1)]
    assert (acc[0] - acc[1]) / (2 * h) == pytest.approx(nu, rel=1e-5)


def test_batch_matches_scalar_calls_and_never_nan():
    base = PMAParams()
    ms = np.array([0.5, 1.0, 1.5])
    par = base.with_changes(ms=ms)
    p = np.array([1.5e5, base.ps, 2.5e5])  # the middle one sits at the supply: valve gain 0
    z = np.array([0.060, 0.065, 0.070])
    zdot = np.array([0.0, 1e-3, -2e-3])
    zddot = np.array([0.0, 0.05, -0.1])
    ref = (np.full(3, 0.06), np.zeros(3), np.zeros(3), np.zeros(3))
    u = flatness_voltage(p, z, zdot, zddot, ref, par, load="vertical", u_max=5.0)
    assert u.shape == (3,) and np.all(np.isfinite(u)) and np.all(np.abs(u) <= 5.0)
    assert abs(u[1]) == 5.0  # saturated where B(ps) = 0
    for i in (0, 2):
        ui = flatness_voltage(p[i], z[i], zdot[i], zddot[i], tuple(r[i] for r in ref),
                              base.with_changes(ms=float(ms[i])), u_max=5.0)
        assert float(ui) == pytest.approx(u[i], rel=1e-12)


def test_mass_flow_inverse_of_thesis_valve():
    from pma_gym.model.valve import thesis_mass_flow

    par = PMAParams()
    for p in (0.9e5, 2.0e5, 3.5e5):  # below ambient, normal, above the supply (B < 0)
        u = float(voltage_for_mass_flow(1e-5, p, par))
        assert float(thesis_mass_flow(u, p, par)) == pytest.approx(1e-5, rel=1e-12)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="ideal"):
        voltage_for_mass_flow(1e-5, 2e5, PMAParams(), valve="ideal")
    with pytest.raises(ValueError, match="knowledge"):
        FlatnessController(knowledge="psychic")
    with pytest.raises(ValueError, match="acceleration"):
        FlatnessController(acceleration="guess")
    with pytest.raises(ValueError, match="plant"):
        FlatnessController(plant="arm")
    with pytest.raises(ValueError, match="load"):
        required_mass_flow(0.0, 2e5, 0.06, 0.0, 0.0, PMAParams(), load="spring")


def test_model_acceleration_is_the_slip_model():
    par = PMAParams()
    plant = Plant(load="vertical", friction="viscous")
    args = (2.0e5, 0.062, 0.004)
    assert float(model_acceleration(*args, par)) == pytest.approx(float(plant.acceleration(*args, par)))


def test_action_is_float32_and_saturated():
    env = PMALengthEnv(scenario="thesis-2", u_max=0.1)
    obs, info = env.reset()
    c = FlatnessController(plant="joint")
    c.reset(env)
    assert c.plant == "length" and c.u_max == 0.1
    a = c.act(obs, info)
    assert a.dtype == np.float32 and a.shape == (1,) and abs(a[0]) <= np.float32(0.1)


# ------------------------------------------------------------------ closed loop


@cache
def run(name: str, reference=None, schedule=None, **kw) -> Trajectory:
    scen = THESIS_SCENARIOS[name]
    if reference is not None:
        scen = dataclasses.replace(scen, reference=reference)
    if schedule is not None:
        scen = dataclasses.replace(scen, schedule=schedule)
    env = (PMALengthEnv if scen.plant == "length" else PMAJointEnv)(scenario=scen)
    return rollout(env, FlatnessController(plant=scen.plant, **kw))


def test_exact_inverse_error_decays_at_the_pole_rate():
    """Viscous plant, oracle: e''' + K2 e'' + K1 e' + K0 e = 0, so with a triple pole at -25
    e(t) = (A + B t + C t^2) exp(-25 t) from e(0), e'(0), e''(0) (start at rest, zddot = 0)."""
    scen = Scenario("inverse", "length", LENGTH_SINE, 0.8, {"ms": 1.0}, (), 0.065, "viscous")
    tr = rollout(PMALengthEnv(scenario=scen), FlatnessController(plant="length"))
    yd, yd1, yd2, _ = LENGTH_SINE(0.0)
    lam = -25.0
    e0, e1, e2 = 0.065 - yd, 0.0 - yd1, 0.0 - yd2
    a = e0
    b = e1 - lam * a
    c = (e2 - 2 * lam * b - lam**2 * a) / 2
    pred = (a + b * tr.t + c * tr.t**2) * np.exp(lam * tr.t)
    assert not tr.terminated
    assert np.max(np.abs(tr.error - pred)) < 0.005 * abs(e0)  # U is held over each 1 ms step
    assert np.max(np.abs(tr.error[tr.t >= 0.7])) < 1e-6  # predicted 2e-8, + the ZOH residual


def test_exp2_length_karnopp_mass_steps():
    s = summarize(run("thesis-2"), band=1e-4, hold=0.1)
    assert 0.2 <= s["onset_time"] <= 0.4  # thesis: set point reached after 0.3 s
    assert 1.7e-3 <= -s["peak_error_1"] <= 2.6e-3  # shortens about 2 mm at the load reduction
    assert 1.2e-3 <= s["peak_error_2"] <= 1.7e-3  # elongates 1.3-1.6 mm at the raise
    assert s["recovery_time_1"] < 0.5 and s["recovery_time_2"] < 0.5
    assert not s["terminated"]


def test_exp4_viscous_error_below_1e6():
    s = summarize(run("thesis-4"), band=1e-6, hold=0.2)
    assert s["onset_time"] < 3.0
    assert s["recovery_time_1"] < 3.0 and s["recovery_time_2"] < 3.0
    assert s["settled_max_error"] < 1e-6
    assert s["stick_fraction"] == 0.0


def test_exp6_joint_mass_steps():
    s = summarize(run("thesis-6"), band=0.01, hold=0.1)
    assert 0.15 <= s["onset_time"] <= 0.35  # thesis: 0.25 s
    assert abs(s["peak_error_1"]) > abs(s["peak_error_2"])
    for k in (1, 2):
        assert 0.05 <= abs(s[f"peak_error_{k}"]) <= 0.2
        assert s[f"recovery_time_{k}"] < 0.5


@pytest.mark.parametrize("name,larger_u", [("thesis-8", True), ("thesis-9", False)])
def test_exp8_9_supply_pressure_steps(name, larger_u):
    tr = run(name)
    nominal = run(name, schedule=())
    assert np.max(np.abs(tr.y - nominal.y)) < 5e-3  # angle essentially unchanged (rad)
    s, s0 = summarize(tr, band=0.01), summarize(nominal, band=0.01, step_times=[3.0, 6.0])
    ratio = s["mean_abs_u_seg_1"] / s0["mean_abs_u_seg_1"]  # during [3, 6) s
    assert (ratio > 1.2) if larger_u else (ratio < 0.8)
    for k in (0, 2):  # before and after: the same supply
        assert s[f"mean_abs_u_seg_{k}"] == pytest.approx(s0[f"mean_abs_u_seg_{k}"], rel=0.2)


def test_exp13_high_velocity_threshold_chatters():
    s12, s13 = summarize(run("thesis-12"), band=0.01), summarize(run("thesis-13"), band=0.01)
    assert s13["total_variation_u"] > 1.5 * s12["total_variation_u"]
    assert s13["rms_error"] > s12["rms_error"]


def test_model_acceleration_locks_in_stick_at_1_rad():
    """docs/model.md 2: with the slip-model acceleration the joint at 1.0 rad sticks with a standing error."""
    model = run("thesis-6", reference=Constant(1.0), acceleration="model")
    measured = run("thesis-6", reference=Constant(1.0), acceleration="measured")
    m = (model.t >= 1.0) & (model.t < 3.0)
    assert np.min(np.abs(model.error[m])) > 0.03
    assert np.mean(model.stick[m]) > 0.95
    assert np.max(np.abs(measured.error[m])) < 0.01
    assert math.isfinite(summarize(measured, band=0.01)["onset_time"])


def test_nominal_knowledge_is_blind_to_the_steps():
    """knowledge='nominal' with the right initial mass equals the oracle until the first step;
    believing 1.5 kg while the plant has 1.0 kg (3-6 s) the sinusoid is tracked worse. (With a
    constant set point a wrong mass leaves no standing error: at rest nu = K0*(yd - y) must be 0
    for the mass flow to vanish, whatever mass the controller believes.)"""
    oracle = run("thesis-5")
    nominal = run("thesis-5", knowledge="nominal", params=PMAParams(ms=1.5))
    before = oracle.t < 3.0
    assert np.max(np.abs(oracle.error[before] - nominal.error[before])) < 1e-12
    late = (oracle.t >= 4.5) & (oracle.t < 6.0)
    assert np.max(np.abs(nominal.error[late])) > 3 * np.max(np.abs(oracle.error[late]))
    back = oracle.t >= 7.5  # the mass is 1.5 kg again: both agree
    assert np.max(np.abs(nominal.error[back])) == pytest.approx(np.max(np.abs(oracle.error[back])), rel=0.01)


def test_pid_baseline_holds_the_joint():
    """The PID (tuned on the nominal joint, see baselines/pid.py) keeps exp 6 in the working
    range and settles within 0.01 rad before each step; it is a baseline, not a match for the
    flatness controller."""
    from baselines import PID

    tr = rollout(PMAJointEnv(scenario="thesis-6"), PID())
    assert not tr.terminated
    s = summarize(tr, band=0.01)
    assert s["onset_time"] < 1.0
    assert s["recovery_time_1"] < 1.0 and s["recovery_time_2"] < 1.0
    with pytest.raises(ValueError, match="plant"):
        PID(plant="arm")
    with pytest.raises(ValueError, match="gains"):
        PID(gains=(1.0, 2.0))


def test_act_batch_on_the_vector_env_matches_single_envs():
    """One controller drives N plants of the batched vector env through the same pure function;
    each plant's error equals that of the single env run (through the mass step at 3 s)."""
    from pma_gym.envs.vector import PMAJointVectorEnv

    names = ["thesis-6", "thesis-8"]
    env = PMAJointVectorEnv(num_envs=len(names), scenario=names)
    ctl = FlatnessController()
    ctl.reset(env)
    obs, info = env.reset(seed=0)
    errs = [info["error"].copy()]
    for _ in range(3500):
        action = ctl.act_batch(obs, info)
        assert action.shape == (2, 1) and action.dtype == np.float32
        obs, _, _, _, info = env.step(action)
        errs.append(info["error"].copy())
    errs = np.array(errs)
    for i, name in enumerate(names):
        np.testing.assert_allclose(errs[:, i], run(name).error[: len(errs)], rtol=0, atol=1e-9)


# ------------------------------------------------------------------ the parameters as the env holds them


def _state_info(n: int) -> dict:
    """A hand-made batched info of ``n`` length plants near 0.065 m, reference 0.06 m at rest."""
    return {"p": np.linspace(1.6e5, 2.4e5, n), "z": np.linspace(0.062, 0.068, n),
            "zdot": np.linspace(-2e-3, 2e-3, n), "zddot": np.linspace(0.1, -0.1, n),
            "ref": np.tile([0.06, 0.0, 0.0, 0.0], (n, 1)), "t": np.full(n, 0.5)}


@pytest.mark.parametrize("acceleration", ["measured", "model"])
def test_oracle_reads_plant_params_columns_of_a_packed_table(acceleration):
    """``info["plant_params"]`` as the batched env holds it (``fast.par_columns`` of a packed table,
    one mass per plant) gives each plant the voltage of a PMAParams with that mass; it is read in
    place of the ``params`` dict (a wrong dict beside it plays no part)."""
    from pma_gym.model import fast

    masses = [0.5, 1.0, 1.5]
    table = fast.param_table(PMAParams(), 3, {"ms": np.array(masses)})
    info = _state_info(3) | {"plant_params": fast.par_columns(table),
                             "params": PMAParams(ms=9.0).as_dict()}
    ctl = FlatnessController(plant="length", acceleration=acceleration)
    u = ctl.act_batch(None, info)
    assert u.shape == (3, 1) and u.dtype == np.float32
    for i, ms in enumerate(masses):
        one = {k: (tuple(v[i]) if k == "ref" else float(v[i])) for k, v in _state_info(3).items()}
        alone = FlatnessController(plant="length", acceleration=acceleration)
        assert alone.act(None, one | {"plant_params": PMAParams(ms=ms)})[0] == u[i, 0]
        assert alone.act(None, one | {"params": PMAParams(ms=ms).as_dict()})[0] == u[i, 0]
    heavy = FlatnessController(plant="length", acceleration=acceleration).act_batch(
        None, _state_info(3) | {"params": PMAParams(ms=9.0).as_dict()})
    assert not np.any(heavy == u)  # the dict alone is read when plant_params is absent


def test_oracle_without_parameters_says_what_it_needs():
    with pytest.raises(ValueError, match="plant_params"):
        FlatnessController(plant="length").act(None, {k: float(v[0]) for k, v in _state_info(1).items()
                                                       if k != "ref"} | {"ref": (0.06, 0, 0, 0)})


def test_single_call_is_row_0_of_the_batch_call():
    """The one-plant ``act`` of a single env's info equals ``act_batch`` on that info made a batch of one."""
    env = PMALengthEnv(scenario="thesis-2")
    obs, info = env.reset(seed=0)
    ctl = FlatnessController(plant="length", acceleration="model")
    ctl.reset(env)
    for _ in range(50):
        as_batch = {k: np.array([v]) for k, v in info.items() if isinstance(v, float)}
        as_batch |= {"ref": np.array([info["ref"]]), "plant_params": env.unwrapped.params}
        a = ctl.act(obs, info)
        assert a.shape == (1,) and a[0] == ctl.act_batch(obs[None], as_batch)[0, 0]
        obs, _, _, _, info = env.step(a)


def test_pid_act_batch_on_the_vector_env_matches_single_envs():
    """One PID drives N plants of the batched env, one integrator per plant: each plant's
    voltages equal those of its own PID on the single env."""
    from baselines import PID
    from pma_gym.envs.vector import PMAJointVectorEnv

    names = ["thesis-6", "thesis-8"]
    env = PMAJointVectorEnv(num_envs=len(names), scenario=names)
    ctl = PID()
    ctl.reset(env)
    obs, info = env.reset(seed=0)
    us = []
    for _ in range(1500):
        action = ctl.act_batch(obs, info)
        assert action.shape == (2, 1) and action.dtype == np.float32
        us.append(action[:, 0])
        obs, _, _, _, info = env.step(action)
    for i, name in enumerate(names):
        single = PMAJointEnv(scenario=name)
        one = PID()
        o, inf = single.reset(seed=0)
        one.reset(single)
        for k in range(len(us)):
            a = one.act(o, inf)
            np.testing.assert_allclose(a[0], us[k][i], rtol=0, atol=1e-5)
            o, _, _, _, inf = single.step(a)


def test_pid_row_at_an_episode_start_clears_its_integrator():
    """A row whose info["t"] is 0 (an autoreset plant) starts with no integral; the others keep theirs."""
    from baselines import PID

    info = {"p": np.full(2, 2.0e5), "z": np.full(2, 0.07), "zdot": np.zeros(2),
            "ref": np.tile([0.065, 0.0, 0.0, 0.0], (2, 1)), "t": np.array([0.1, 0.1])}
    pid = PID(plant="length", gains=(0.0, 1e8, 0.0, 1e-4), feedforward=False, u_max=1e9, dt=1e-3)
    first = pid.act_batch(None, info)[:, 0]
    again = pid.act_batch(None, info | {"t": np.array([0.101, 0.0])})[:, 0]
    # u = Kp_p (Ki int(e) - p) with e = 5e-3 m: the integral after one step is e*dt
    assert first == pytest.approx(1e-4 * (0.0 - 2.0e5))
    assert again[0] == pytest.approx(1e-4 * (1e8 * 5e-3 * 1e-3 - 2.0e5), rel=1e-12)
    assert again[1] == pytest.approx(first[1])
