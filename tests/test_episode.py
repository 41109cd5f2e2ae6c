"""Settings, the start of an episode and the parameter schedule (pma_gym.envs.episode), and the
checks and parameter table both envs share (pma_gym.envs.engine)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import pma_gym  # noqa: F401  (registers the ids)
from pma_gym.envs.engine import ParamTable, check_actions, check_options, one_action
from pma_gym.envs.episode import EnvSettings, ParamSchedule, start_episode
from pma_gym.model import fast
from pma_gym.params import ATM, PMAParams
from pma_gym.plants import PLANTS
from pma_gym.references import Constant
from pma_gym.scenarios import ParamStep, Scenario, get_scenario


def _scenario(**kw) -> Scenario:
    return Scenario(name="s", plant="length", reference=Constant(0.06), duration=1.0, **kw)


def test_schedule_applies_steps_in_order_from_their_time_on() -> None:
    sc = _scenario(schedule=(ParamStep(0.3, {"ms": 1.2}), ParamStep(0.6, {"ms": 0.8})))
    sched = ParamSchedule(sc)
    par = PMAParams()
    assert sched.next_time == 0.3 and not sched.due(0.29)
    par = sched.apply(par, 0.3 - 1e-10)  # the time grid's rounding is forgiven
    assert par.ms == 1.2 and sched.next_time == 0.6
    par = sched.apply(par, 1.0)
    assert par.ms == 0.8 and sched.next_time == float("inf")


def test_start_at_rest_at_the_equilibrium_pressure() -> None:
    ep = start_episode(EnvSettings(plant="length"), _scenario(z_init=0.065))
    p, z, zdot = ep.state
    par = PMAParams()
    # (4.48): p = (ms*g - K*z) / (dV/dz) + p0 with dV/dz = pi f^2/(4 h^2) (h^2 - 3 z^2)
    dvdz = 3.141592653589793 * par.f**2 / (4 * par.h**2) * (par.h**2 - 3 * z**2)
    assert p == pytest.approx((par.ms * par.g - par.K * z) / dvdz + par.p0, rel=1e-12)
    assert (z, zdot) == (0.065, 0.0)
    assert ep.n_steps == 1000 and ep.friction == "karnopp"


def test_bad_settings_name_the_value() -> None:
    with pytest.raises(ValueError, match="dt = -1"):
        EnvSettings(dt=-1)
    with pytest.raises(ValueError, match="valid plants"):
        EnvSettings(plant="arm")
    with pytest.raises(ValueError, match="rate_weight = True"):
        EnvSettings(rate_weight=True)
    with pytest.raises(ValueError, match="longer than the scenario"):
        start_episode(EnvSettings(dt=2.0), _scenario())


def test_params_a_scenario_overrides_are_named_in_a_warning() -> None:
    with pytest.warns(UserWarning, match=r"params \{'ms': 2.0\} are overridden by scenario 'thesis-6'"):
        env = gym.make("pma_gym/PMAJoint-v0", params={"ms": 2.0}, disable_env_checker=True)
        _, info = env.reset(seed=0)
    assert info["params"]["ms"] == 0.75  # the scenario's, as the warning says
    env = gym.make("pma_gym/PMALength-v0", scenario=get_scenario("thesis-1-0.5kg", "length"),
                   params={"ps": 5 * ATM}, disable_env_checker=True)
    assert env.reset(seed=0)[1]["params"]["ps"] == 5 * ATM  # not overridden: no warning, value kept


def test_settings_take_a_plant_kind_object_or_its_name() -> None:
    by_object, by_name = EnvSettings(plant=PLANTS["joint"]), EnvSettings(plant="joint")
    assert by_object.kind is by_name.kind is PLANTS["joint"] and by_object.plant == "joint"


def test_param_table_steps_act_from_their_time_on_for_each_plant() -> None:
    sc = _scenario(params={"ms": 1.2}, schedule=(ParamStep(0.3, {"ms": 0.8}),))
    table = ParamTable(2)
    for i in range(2):
        table.start(i, sc.initial_params(), ParamSchedule(sc))  # each plant its own copy of the schedule
    ms = fast.PAR_FIELDS.index("ms")
    assert table.advance(0.2) is table.table and table.table[ms].tolist() == [1.2, 1.2]
    acted = table.advance(np.array([0.3 - 1e-10, 0.29]))  # the first is due (grid rounding forgiven)
    assert acted[ms].tolist() == [1.2, 1.2] and table.table[ms].tolist() == [0.8, 1.2]
    assert table.params[0].ms == 0.8 and table.params[1].ms == 1.2
    acted = table.advance(np.array([0.31, 0.31]))
    assert acted[ms].tolist() == [0.8, 1.2] and table.table[ms].tolist() == [0.8, 0.8]


def test_reset_options_are_checked_once_for_both_envs() -> None:
    mask, opts = check_options({"state": (3e5, 0.065, 0.0)}, 2, batched=True)
    assert mask is None and opts["state"] == [(3e5, 0.065, 0.0)] * 2
    single = r"unknown reset option\(s\) \['speed'\]; valid are \['scenario', 'state'\]"
    with pytest.raises(ValueError, match=single):
        check_options({"speed": 1}, 1, batched=False)
    with pytest.raises(ValueError, match="reset_mask"):
        check_options({"reset_mask": [1, 0]}, 2, batched=True)
    with pytest.raises(ValueError, match="must be a dict"):
        check_options(["scenario"], 1, batched=False)


def test_actions_are_clipped_and_non_finite_ones_named() -> None:
    assert check_actions([[7.0], [-1.0]], 2, 5.0).tolist() == [5.0, -1.0]
    assert one_action(np.array([-9.0], dtype=np.float32), 5.0) == -5.0 and one_action(2, 5.0) == 2.0
    with pytest.raises(ValueError, match=r"actions of envs \[1\] are not finite"):
        check_actions([0.0, np.nan], 2, 5.0)
    with pytest.raises(ValueError, match="one finite voltage"):
        one_action(np.array([np.inf]), 5.0)
