"""A realistic rig drawn per episode (pma_gym.model.rig_randomization) in both envs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pma_gym.envs import PMAJointEnv, PMALengthEnv
from pma_gym.envs.vector import PMAVectorEnv
from pma_gym.model.actuator import Actuator
from pma_gym.model.rig_randomization import RigRandomization
from pma_gym.model.sensors import Sensors
from pma_gym.scenarios import get_scenario

#: the realistic rig's figures as its docstrings derive them (data sheet values)
P_NOISE, LENGTH_NOISE, P_OFFSET = 3000.0, 0.1 / 4096 / 2, 15e3
ZERO_SPREAD = RigRandomization(noise=(1, 1), pressure_offset=(P_OFFSET, P_OFFSET), delay=(2, 2),
                               lag_hz=(100, 100), dead_time=(3, 3), deadband=(0.1, 0.1))


def _drive(env, steps, seed=0):
    """Observations, readings and valve voltages of ``steps`` steps after a reset, a sine command."""
    obs, info = env.reset(seed=seed)
    rows = [np.r_[np.ravel(obs), np.ravel(info["p_meas"]), np.ravel(info["y_meas"])]]
    for k in range(steps):
        u = float(np.float32(0.3 * math.sin(0.03 * k)))  # the same voltage in both envs
        batched = hasattr(env, "num_envs")
        action = np.full((env.num_envs, 1), u) if batched else np.array([u], dtype=np.float32)
        obs, _, _, _, info = env.step(action)
        rows.append(np.r_[np.ravel(obs), np.ravel(info["p_meas"]), np.ravel(info["y_meas"]),
                          np.ravel(info["u_valve"])])
    return rows, info


def test_draws_lie_in_their_ranges_and_cover_them() -> None:
    env = PMAVectorEnv(num_envs=500, plant="length", sensors="randomized", valve_dynamics="randomized")
    _, info = env.reset(seed=0)
    rig = info["rig"]
    checks = {  # drawn figure -> (its range, in the figure's units)
        "pressure_noise": (0.5 * P_NOISE, 2.0 * P_NOISE),
        "length_noise": (0.5 * LENGTH_NOISE, 2.0 * LENGTH_NOISE),
        "pressure_offset": (-15e3, 15e3), "lag_hz": (50.0, 200.0), "deadband": (0.05, 0.15)}
    for name, (lo, hi) in checks.items():
        v = rig[name]
        assert lo <= v.min() and v.max() <= hi, name
        assert v.min() < lo + 0.02 * (hi - lo) and v.max() > hi - 0.02 * (hi - lo), name  # covered
    assert sorted(set(rig["delay"].tolist())) == [1, 2, 3]
    assert sorted(set(rig["dead_time"].tolist())) == [2, 3, 4]
    assert np.all(rig["_delay"])


def test_the_same_seed_gives_the_same_draws_another_seed_others() -> None:
    def draws(seed):
        env = PMALengthEnv(sensors="randomized", valve_dynamics="randomized")
        out = [env.reset(seed=seed)[1]["rig"]]
        out += [env.reset()[1]["rig"] for _ in range(3)]  # the episodes after the seeded one
        return out

    first = draws(7)
    assert draws(7) == first
    other = draws(8)
    assert all(a["lag_hz"] != b["lag_hz"] and a["pressure_offset"] != b["pressure_offset"]
               for a, b in zip(first, other, strict=True))
    assert len({d["lag_hz"] for d in first}) == 4  # each episode draws anew


@pytest.mark.parametrize("plant, cls", [("length", PMALengthEnv), ("joint", PMAJointEnv)])
def test_single_and_batched_envs_agree(plant, cls) -> None:
    """Row i of a batched env reset with seed s is the single env reset with seed s + i: the
    same draws and the same observations, in the episode and after the next reset."""
    kw = {"sensors": "randomized", "valve_dynamics": "randomized"}
    venv = PMAVectorEnv(num_envs=3, plant=plant, **kw)
    rows, vinfo = _drive(venv, 120, seed=4)
    single_env = cls(**kw)
    single, info = _drive(single_env, 120, seed=6)
    first_lag = info["rig"]["lag_hz"]
    cols = venv.single_observation_space.shape[0]
    for a, b in zip(rows, single, strict=True):
        n_obs = 3 * cols
        np.testing.assert_array_equal(a[:n_obs].reshape(3, cols)[2], b[:cols])
        np.testing.assert_array_equal(a[n_obs:].reshape(-1, 3)[:, 2], b[cols:])
    assert {k: v[2].item() for k, v in vinfo["rig"].items() if not k.startswith("_")} == info["rig"]
    rows, vinfo = _drive(venv, 30, seed=None)  # the next episodes, from the same generators
    again, info = _drive(single_env, 30, seed=None)
    for a, b in zip(rows, again, strict=True):
        np.testing.assert_array_equal(a[:3 * cols].reshape(3, cols)[2], b[:cols])
    assert vinfo["rig"]["lag_hz"][2] == info["rig"]["lag_hz"] != first_lag


def test_a_rig_drawn_with_zero_spread_is_the_realistic_rig_bit_for_bit() -> None:
    for make in (lambda **kw: PMAJointEnv(**kw), lambda **kw: PMAVectorEnv(num_envs=2, plant="joint", **kw)):
        drawn, _ = _drive(make(sensors=ZERO_SPREAD, valve_dynamics=ZERO_SPREAD), 150)
        fixed, _ = _drive(make(sensors="realistic", valve_dynamics="realistic"), 150)
        for a, b in zip(drawn, fixed, strict=True):
            np.testing.assert_array_equal(a, b)


def test_each_drawn_rig_acts_as_the_fixed_parts_with_its_figures() -> None:
    """Without noise (no draws in the episode), a drawn rig's readings and valve voltages are
    those of ``Sensors`` and ``Actuator`` given the drawn figures."""
    ranges = RigRandomization(noise=(0, 0))
    env = PMALengthEnv(sensors=ranges, valve_dynamics=ranges)
    for seed in (0, 1, 2):
        drawn, _ = _drive(env, 60, seed=seed)
        f = env.reset(seed=seed)[1]["rig"]
        sensors = Sensors(pressure_offset=f["pressure_offset"], pressure_resolution=10e5 / 4096,
                          length_resolution=0.1 / 4096, delay=f["delay"], velocity=False)
        valve = Actuator(bandwidth=f["lag_hz"], dead_time=f["dead_time"], deadband=f["deadband"])
        fixed, _ = _drive(PMALengthEnv(sensors=sensors, valve_dynamics=valve), 60, seed=seed)
        for a, b in zip(drawn, fixed, strict=True):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("field, value", [
    ("noise", (-0.5, 1.0)), ("lag_hz", (0.0, 100.0)), ("lag_hz", (200.0, 50.0)), ("delay", (1.5, 2)),
    ("dead_time", (-1, 2)), ("deadband", (0.1, math.inf)), ("pressure_offset", (0.0, math.nan)),
    ("delay", 2), ("deadband", (0.1, 0.2, 0.3))])
def test_bad_ranges_name_the_value(field, value) -> None:
    with pytest.raises(ValueError, match=f"RigRandomization.{field} = .*not allowed.*pair"):
        RigRandomization(**{field: value})


def test_unknown_names_list_randomized() -> None:
    for kw in ({"sensors": "random"}, {"valve_dynamics": "random"}):
        with pytest.raises(ValueError, match=r"'random'.*'randomized'.*RigRandomization"):
            PMALengthEnv(**kw)


def test_a_partial_reset_draws_only_the_rows_reset_from_their_generators() -> None:
    """Row 1 reset alone draws its next rig as the single env's next reset does; rows 0 and 2 keep theirs."""
    kw = {"sensors": "randomized", "valve_dynamics": "randomized"}
    venv = PMAVectorEnv(num_envs=3, plant="length", **kw)
    first = venv.reset(seed=10)[1]["rig"]
    _, info = venv.reset(options={"reset_mask": np.array([False, True, False])})
    single = PMALengthEnv(**kw)
    single.reset(seed=11)
    assert info["rig"]["lag_hz"][1] == single.reset()[1]["rig"]["lag_hz"] != first["lag_hz"][1]
    assert info["rig"]["_lag_hz"].tolist() == [False, True, False]
    rig = venv.step(np.zeros((3, 1)))[-1]["rig"]
    np.testing.assert_array_equal(rig["lag_hz"][[0, 2]], first["lag_hz"][[0, 2]])


def test_an_autoreset_draws_the_next_rig_as_the_single_env_reset() -> None:
    """An episode of 20 steps: the batched env's autoreset gives each row the rig and the
    observations of the single env's next reset."""
    short = dataclasses.replace(get_scenario("thesis-2", "length"), duration=0.02, schedule=())
    kw = {"sensors": "randomized", "valve_dynamics": "randomized", "scenario": short}
    venv = PMAVectorEnv(num_envs=2, plant="length", **kw)
    venv.reset(seed=20)
    for _ in range(21):  # the 21st step is the reset one (autoreset on the next step)
        obs, _, _, _, info = venv.step(np.zeros((2, 1)))
    single = PMALengthEnv(**kw)
    single.reset(seed=21)
    for _ in range(20):
        single.step(np.zeros(1, dtype=np.float32))
    sobs, sinfo = single.reset()
    np.testing.assert_array_equal(obs[1], sobs)
    assert info["rig"]["lag_hz"][1] == sinfo["rig"]["lag_hz"]
