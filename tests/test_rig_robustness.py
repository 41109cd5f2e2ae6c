"""The robustness table's perturbed rigs, and the rig PID (``baselines.rig_pid``).

The realistic figures are those of ``pma_gym.model.sensors`` and ``pma_gym.model.actuator``'s
docstrings (SPAU transmitter: 3 kPa noise, 15 kPa offset; 2 samples of delay; MPYE valve: 100 Hz,
0.1 V deadband; 1 m of tubing: 3 ms); each perturbed rig must differ in one figure, by the
amount the table states.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from baselines.pid import PID, cascade_voltage
from baselines.rig import RigFlatnessController
from baselines.rig_pid import RigPID
from pma_gym.envs import PMAJointEnv
from pma_gym.model.actuator import Actuator
from pma_gym.model.sensors import Sensors
from pma_gym.rollout import rollout
from pma_gym.scenarios import SCENARIOS

_spec = importlib.util.spec_from_file_location(
    "rig_robustness", Path(__file__).resolve().parents[1] / "scripts" / "rig_robustness.py")
robust = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(robust)

#: field -> (nominal, perturbed) for each rig, from the figures above and the stated amounts
CHANGED = {
    "delay+1": {"delay": (2, 3)},
    "valve-50Hz": {"bandwidth": (100.0, 50.0)},
    "noise-x2": {"pressure_noise": (3000.0, 6000.0)},  # the angle encoder's noise: 0, twice 0
    "offset+30kPa": {"pressure_offset": (15e3, 45e3)},
}


def _figures(sensors: Sensors, valve: Actuator) -> dict:
    fig = {f.name: getattr(sensors, f.name) for f in dataclasses.fields(sensors) if f.init}
    fig.update(bandwidth=valve.bandwidth, dead_time=valve.delay, deadband=valve.deadband)
    return fig


def test_nominal_rig_is_the_realistic_one() -> None:
    fig = _figures(*robust.rig("nominal"))
    assert (fig["delay"], fig["pressure_noise"], fig["pressure_offset"]) == (2, 3000.0, 15e3)
    assert (fig["bandwidth"], fig["dead_time"], fig["deadband"]) == (100.0, 3, 0.1)
    assert fig["length_noise"] == 0.0 and fig["length_resolution"] == pytest.approx(2 * math.pi / 4096)


@pytest.mark.parametrize("name", list(CHANGED))
def test_perturbed_rig_differs_in_one_figure_by_the_stated_amount(name: str) -> None:
    nominal, perturbed = _figures(*robust.rig("nominal")), _figures(*robust.rig(name))
    diff = {k: (nominal[k], perturbed[k]) for k in nominal if nominal[k] != perturbed[k]}
    assert diff == CHANGED[name]


def test_delay_line_of_one_more_sample() -> None:
    """The delay+1 rig reads the state of 3 samples before (the rest state before that)."""
    sensors = robust.rig("delay+1")[0].fresh()
    noiseless = dataclasses.replace(sensors, pressure_noise=0.0, pressure_offset=0.0, pressure_resolution=0.0)
    noiseless.reset(1, (np.array([100.0]), np.array([0.0])))
    got = [float(noiseless.measure(np.array([1e5 + k]), np.array([0.0]), None)[0][0]) for k in range(6)]
    assert got == [100.0, 100.0, 100.0, 1e5, 1e5 + 1, 1e5 + 2]


def test_slow_valve_lag_factor() -> None:
    """The 50 Hz lag decays by exp(-2 pi 50 Hz 1 ms) = 0.7304 per step: a held 1 V command's spool
    after one step, from rest."""
    valve = robust.rig("valve-50Hz")[1]
    bare = Actuator(valve.bandwidth, 0, 0.0, valve.dt)
    bare.reset(1)
    bare.apply(np.array([1.0]))
    assert bare._state["x"][0] == pytest.approx(1.0 - 0.730403, abs=1e-6)


def test_offset_rig_reads_30_kpa_more() -> None:
    """With the same noise draws the offset rig's reading is 30 kPa above the nominal's, to one ADC step."""
    p = np.array([3e5])
    nominal, shifted = robust.rig("nominal")[0], robust.rig("offset+30kPa")[0]
    a = nominal.read(p, np.array([0.0]), np.random.default_rng(1))[0]
    b = shifted.read(p, np.array([0.0]), np.random.default_rng(1))[0]
    assert abs(float(b[0] - a[0]) - 30e3) <= nominal.pressure_resolution


def test_noise_rig_doubles_the_pressure_noise() -> None:
    """The noise-x2 rig's pressure reading scatters with twice the nominal's standard deviation
    (3 kPa -> 6 kPa; the 244 Pa ADC step adds about 70 Pa)."""
    sensors = robust.rig("noise-x2")[0]
    p = np.full(20000, 3e5)
    read = sensors.read(p, np.zeros_like(p), np.random.default_rng(0))[0]
    assert float(np.std(read)) == pytest.approx(6000.0, rel=0.03)


def test_controllers_believe_the_nominal_rig() -> None:
    """Reset through ``Believing``, the rig-ready controller takes the twin's 2 samples of delay
    and 100 Hz valve, not the perturbed env's."""
    sc = SCENARIOS["thesis-8"]
    told = PMAJointEnv(scenario=sc, sensors="realistic", valve_dynamics="realistic")
    sensors, valve = robust.rig("delay+1")
    ctrl = RigFlatnessController(plant="joint")
    robust.Believing(ctrl, told).reset(PMAJointEnv(scenario=sc, sensors=sensors, valve_dynamics=valve))
    assert ctrl.ds == 2 and ctrl._model.tau == pytest.approx(1.0 / (2.0 * math.pi * 100.0))
    ctrl2 = RigFlatnessController(plant="joint")
    robust.Believing(ctrl2, told).reset(PMAJointEnv(scenario=sc, sensors=robust.rig("valve-50Hz")[0],
                                                    valve_dynamics=robust.rig("valve-50Hz")[1]))
    assert ctrl2._model.tau == pytest.approx(1.0 / (2.0 * math.pi * 100.0))


def test_unknown_rig_is_refused() -> None:
    with pytest.raises(ValueError, match="valid names"):
        robust.rig("delay+2")


# --------------------------------------------------------------------------- the rig PID


def test_cascade_voltage_by_hand() -> None:
    """Kp_p (p_ff + Kp e + Ki I + Kd e' - p) with round numbers: 1e-4 (2e5 + 1e3 + 50 + 20 - 2e5) V."""
    u = cascade_voltage((1e6, 1e5, 1e4, 1e-4), 1e-3, 2e-3, 5e-4, 2e5, 2e5)
    assert u == pytest.approx(1e-4 * (1e3 + 50.0 + 20.0))


def test_rig_pid_is_the_pid_on_the_ideal_rig() -> None:
    """Exact state, no delays, no lag and no hold: the PID's commands bit for bit (same gains)."""
    sc = SCENARIOS["thesis-7"]
    gains = (5e7, 2.5e8, 1e6, 1e-4)
    a = rollout(PMAJointEnv(scenario=sc), PID(plant="joint", gains=gains), seed=0)
    b = rollout(PMAJointEnv(scenario=sc), RigPID(plant="joint", gains=gains), seed=0)
    assert np.array_equal(a.u, b.u) and np.array_equal(a.y, b.y)


def test_rig_pid_refuses_bad_gains() -> None:
    with pytest.raises(ValueError, match="four finite numbers"):
        RigPID(gains=(1.0, 2.0, float("nan"), 3.0))


def test_rig_pid_sweep_settings_scale_the_pid_gains() -> None:
    """Factors on the PID's joint gains (5e7, 2.5e8, 1e6, 1e-4), as the PID's own sweep."""
    from train import sweep

    got = sweep.baseline_settings("rig-pid", {"kp": 2.0, "ki": 0.5, "kd": 1.0, "kp_p": 3.0})["gains"]
    assert got == pytest.approx([1e8, 1.25e8, 1e6, 3e-4])


def test_baseline_sweep_takes_only_env_kwargs_from_overrides() -> None:
    from train import sweep

    rig = {"env_kwargs": {"sensors": "realistic", "valve_dynamics": "realistic"}}
    plan = sweep.baseline_plan({}, "rig-pid", None, "pma_gym/PMAJoint-v0", 2, None, rig)
    assert plan.fixed["env_kwargs"] == rig["env_kwargs"] and plan.fixed["base"] == "rig-pid"
    assert sweep.baseline_plan({}, "pid", None, "pma_gym/PMAJoint-v0", 2, None).fixed["env_kwargs"] == {}
    with pytest.raises(ValueError, match="only env_kwargs"):
        sweep.baseline_plan({}, "rig-pid", None, "pma_gym/PMAJoint-v0", 2, None, {"gamma": 0.9})


def test_rig_pid_baseline_name_builds_the_rig_pid() -> None:
    from baselines import specs

    c = specs.BaselineConfig("rig-pid", gains=(1.0, 2.0, 3.0, 4.0))
    policy = specs.build(c, SCENARIOS["thesis-8"])
    assert isinstance(policy, RigPID) and policy.pid_gains == (1.0, 2.0, 3.0, 4.0)
    with pytest.raises(ValueError, match="poles are a flatness"):
        specs.BaselineConfig("rig-pid", poles=(-30.0, -30.0, -30.0))
