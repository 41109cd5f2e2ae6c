"""The rig-ready flatness controller (baselines.rig): its predictor, its reduction to the thesis
controller on the ideal rig, and its observer's accuracy on the realistic rig."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines import FlatnessController
from baselines.rig import RigFlatnessController, RigModel, valve_step
from pma_gym.envs import PMAJointEnv, PMALengthEnv
from pma_gym.model.sensors import Sensors
from pma_gym.params import PMAParams
from pma_gym.rollout import rollout
from pma_gym.scenarios import SCENARIOS
from pma_gym.scenarios.benchmark import nominal_params

ENVS = {"length": PMALengthEnv, "joint": PMAJointEnv}


def _run(env, ctrl, t_end):
    """(true states, infos) of a closed-loop run to t_end, with the controller's estimates."""
    obs, info = env.reset(seed=0)
    ctrl.reset(env)
    rows = []
    while info["t"] < t_end:
        action = ctrl.act(obs, info)
        rows.append((info, ctrl.estimate, float(action[0])))
        obs, _, terminated, _, info = env.step(action)
        assert not terminated, info.get("termination_reason")
    return rows


@pytest.mark.parametrize("name", ["thesis-3", "thesis-8"])
def test_predictor_with_exact_knowledge_gives_the_true_state(name):
    # exact readings (no noise, offset or ADC) two samples late and the realistic valve: the
    # model stepped from the true state of 5 steps ago over the buffered commands is the true state
    sc = SCENARIOS[name]
    env = ENVS[sc.plant](scenario=sc, sensors=Sensors(delay=2, velocity=False), valve_dynamics="realistic")
    rows = _run(env, RigFlatnessController(plant=sc.plant, knowledge="oracle"), 1.0)
    model = RigModel(env, PMAParams(**rows[0][0]["params"]))
    u = [r[2] for r in rows]
    dead, lag = env.valve_dynamics.delay, (model.a, model.w)
    inputs = [0.0] * dead + u  # the spool's input of each step: the command dv steps before
    spool = [0.0]
    for j in range(len(rows)):
        eff, s = valve_step(inputs[j], spool[-1], *lag, model.width)
        spool.append(s)
        # the valve model is the env's: its effective voltage is the one the plant got
        assert eff == pytest.approx(rows[j + 1][0]["u_valve"] if j + 1 < len(rows) else eff, abs=1e-12)
    ahead = 5
    for k in range(ahead, len(rows), 37):
        i0 = rows[k - ahead][0]
        x, _ = model.predict((i0["p"], i0["z"], i0["zdot"]), spool[k - ahead], inputs[k - ahead:k])
        true = rows[k][0]
        # the plant reports a state that sticks at the step's end with z' = 0 (its next step
        # starts from rest); the model's step leaves that to its next step: the same state
        x = (x[0], x[1], 0.0 if model.plant.stuck(*x, model.params) else x[2])
        assert x[0] == pytest.approx(true["p"], rel=1e-10)
        assert x[1] == pytest.approx(true["z"], rel=1e-12)
        assert x[2] == pytest.approx(true["zdot"], rel=1e-8, abs=1e-12)


@pytest.mark.parametrize("name", ["thesis-3", "thesis-8", "thesis-10"])
@pytest.mark.parametrize("knowledge", ["oracle", "nominal"])
def test_ideal_rig_gives_the_thesis_controllers_voltages_bit_for_bit(name, knowledge):
    sc = SCENARIOS[name]
    kw = {"params": nominal_params(sc)} if knowledge == "nominal" else {}
    trajs = [rollout(ENVS[sc.plant](scenario=sc), ctrl, seed=0) for ctrl in (
        FlatnessController(plant=sc.plant, knowledge=knowledge, **kw),
        RigFlatnessController(plant=sc.plant, knowledge=knowledge, **kw))]
    assert np.array_equal(trajs[0].u, trajs[1].u)


# Bounds from the noise figures (pma_gym.model.sensors), for t >= 1 s with the rig-ready oracle:
# * pressure: the transmitter's noise, 3 kPa (a raw reading errs by the 15 kPa offset too);
# * output: twice one reading's own error, sqrt(noise^2 + step^2 / 12) (length: 12.2 um noise and
#   a 24.4 um step, 14.1 um; joint: the 1.53 mrad step, 0.44 mrad), mapped to the length;
# * rate: two readings' errors over the 5 ms the loop's delays span, sqrt(2) * that error / 5 ms.
@pytest.mark.parametrize("name", ["thesis-3", "thesis-8"])
def test_observer_on_the_realistic_rig_is_within_the_noise_bounds(name):
    sc = SCENARIOS[name]
    env = ENVS[sc.plant](scenario=sc, sensors="realistic", valve_dynamics="realistic")
    rows = _run(env, RigFlatnessController(plant=sc.plant, knowledge="oracle"), 2.0)
    late = [(i, e) for i, e, _ in rows if i["t"] >= 1.0]
    err = np.array([[e[0] - i["p"], e[1] - i["z"], e[2] - i["zdot"]] for i, e in late])
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    # one reading's error in the output (the sensor's noise and its step's rounding), mapped to the
    # length through dz/dy at the run's mean output (1 for the length plant)
    resolution, noise = env.kind.output_sensor
    par = PMAParams(**rows[0][0]["params"])
    y = float(np.mean([i[env.kind.output_key] for i, _ in late]))
    dz_dy = abs(env.kind.to_length(y + 1e-6, par) - env.kind.to_length(y - 1e-6, par)) / 2e-6
    reading = math.hypot(noise, resolution / math.sqrt(12.0)) * dz_dy
    assert rms[0] < 3000.0
    assert rms[1] < 2.0 * reading
    assert rms[2] < math.sqrt(2.0) * reading / 5e-3


def test_rig_baselines_are_selectable_by_name():
    from baselines import specs

    sc = SCENARIOS["thesis-6"]
    ctrl = specs.build("rig-flatness-nominal", sc)
    assert isinstance(ctrl, RigFlatnessController) and ctrl.knowledge == "nominal"
    assert ctrl.params == nominal_params(sc)
    assert specs.build("rig-flatness-oracle", sc).knowledge == "oracle"
    with pytest.raises(ValueError, match="every env step"):
        specs.parse("rig-flatness-oracle@10ms")


def test_stick_hold_keeps_the_joint_on_a_constant_set_point_with_the_valve_closed():
    # thesis-8 holds 1.2 rad, ps constant until 3 s: once at rest within one encoder step (a
    # 12 bit encoder, 2 pi / 4096 rad) of the set point, the valve stays closed and the joint stuck
    sc = SCENARIOS["thesis-8"]
    env = PMAJointEnv(scenario=sc, sensors="realistic", valve_dynamics="realistic")
    ctrl = RigFlatnessController(plant="joint", knowledge="nominal", params=nominal_params(sc))
    late = [(i, u) for i, _, u in _run(env, ctrl, 3.0) if i["t"] >= 1.0]
    assert max(abs(i["error"]) for i, _ in late) < 2 * math.pi / 4096
    assert all(u == 0.0 for _, u in late)


@pytest.mark.parametrize("kw, match", [
    ({"hold": -1.0}, "hold"), ({"hold": math.nan}, "hold"),
    ({"process_noise": (100.0, 1e-7, 1e-4)}, "process_noise"),
    ({"process_noise": (100.0, 0.0, 1e-4, 0.3)}, "process_noise"),
    ({"rig_poles": (1.0, -40.0, -40.0)}, "negative real part"),
])
def test_bad_rig_settings_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        RigFlatnessController(**kw)


@pytest.mark.parametrize("name", ["thesis-2", "thesis-4"])
def test_length_plant_on_the_realistic_rig_stays_in_range_from_its_start(name):
    # the joint's faster rig poles drove the length plant out of its range within 0.2 s; the
    # length plant keeps the thesis' poles on a rig (_run asserts that no step terminates)
    sc = SCENARIOS[name]
    env = ENVS[sc.plant](scenario=sc, sensors="realistic", valve_dynamics="realistic")
    _run(env, RigFlatnessController(plant=sc.plant, knowledge="nominal", params=nominal_params(sc)), 1.0)
