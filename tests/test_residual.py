"""The residual agent's rule and its batched env: hand values, and the batched env against the
single-env wrapper it replaces in training."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import pma_gym  # noqa: F401
from baselines import FlatnessController
from pma_gym.params import PMAParams
from pma_gym.rollout import rollout

pytest.importorskip("stable_baselines3")
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402

from train.residual import ResidualRule, ResidualStep  # noqa: E402
from train.residual_vec import make_residual_vec_env  # noqa: E402
from train.wrappers import make_env  # noqa: E402

DIRECT = {"scale": 1.0, "nominal": {"ms": 0.75}}
RATE = {"scale": 1.0, "rate": 20.0, "deadband": 0.1, "change_weight": 0.05, "nominal": {"ms": 0.75}}
BAND = {"scale": 1.0, "band": 0.1, "nominal": {"ms": 0.75}}
BASIS = {"scale": 1.0, "basis": -35.0, "change_weight": 0.05, "tv_weight": 0.2, "nominal": {"ms": 0.75}}


def test_direct_rule_sets_the_correction_to_scale_times_the_action():
    rule = ResidualRule(scale=2.0)
    np.testing.assert_array_equal(rule.next_correction(0.7, np.array([-1.5, -0.25, 0.0, 0.5, 3.0]), 0.01),
                                  [-2.0, -0.5, 0.0, 1.0, 2.0])
    assert rule.n_extra == 1


def test_rate_rule_moves_the_correction_past_the_deadband_and_stops_at_the_bound():
    rule = ResidualRule(scale=1.0, rate=20.0, deadband=0.1)  # at most 0.2 V per 10 ms
    c = np.array([0.3, 0.3, 0.3, 0.3, 0.9, -0.95])
    a = np.array([0.1, -0.05, 1.0, -0.55, 1.0, -1.0])
    # (|a| - 0.1) / 0.9 of 0.2 V: 0, 0, +0.2, -0.1; then clipped at +-1 V
    np.testing.assert_allclose(rule.next_correction(c, a, 0.01), [0.3, 0.3, 0.5, 0.2, 1.0, -1.0], atol=1e-15)
    assert rule.n_extra == 2


def test_direct_rule_with_a_band_holds_the_correction_until_the_action_leaves_the_band():
    rule = ResidualRule(scale=1.0, band=0.1)
    c = np.array([0.3, 0.3, 0.3, -0.2])
    a = np.array([0.35, 0.25, 0.45, 0.5])  # targets 0.35, 0.25 (within 0.1: held), 0.45, 0.5 (moved)
    np.testing.assert_array_equal(rule.next_correction(c, a, 0.01), [0.3, 0.3, 0.45, 0.5])
    assert rule.n_extra == 2


def test_change_charge_is_the_weighted_total_variation_of_the_correction():
    rule = ResidualRule(scale=2.0, rate=20.0, deadband=0.1, change_weight=0.5)
    np.testing.assert_allclose(rule.change_charge(np.array([0.3, 0.3, -1.0]), np.array([0.5, 0.3, -0.2])),
                               [0.5 * 0.2 / 2, 0.0, 0.5 * 0.8 / 2])
    assert ResidualRule().change_charge(0.0, 1.0) == 0.0


@pytest.mark.parametrize("settings, match", [
    ({"scale": 0.0}, r"residual scale = 0\.0 V"),
    ({"rate": -1.0}, r"residual rate = -1\.0 V/s"),
    ({"rate": 5.0, "deadband": 1.0}, r"residual deadband = 1\.0 .*\[0, 1\)"),
    ({"deadband": 0.2}, "deadband needs a rate"),
    ({"band": 2.5, "scale": 1.0}, r"residual band = 2\.5 V .*\[0, 2\*scale\)"),
    ({"band": 0.1, "rate": 5.0}, "band is for the direct rule"),
    ({"change_weight": -0.1}, r"change_weight = -0\.1 .*>= 0"),
    ({"basis": [-35.0, 0.0, -35.0]}, r"residual basis = \(-35\.0, 0\.0, -35\.0\) .*three negative"),
    ({"basis": [-35.0, -35.0]}, r"residual basis = \(-35\.0, -35\.0\) .*three negative"),
    ({"scal": 1.0}, r"\['scal'\] are not allowed; valid keys are \['scale', 'nominal', 'rate', "
                    r"'deadband', 'band', 'change_weight', 'basis', 'tv_weight'\]"),
    ({"tv_weight": -1.0}, r"residual tv_weight = -1\.0 .*>= 0"),
])
def test_bad_residual_settings_are_refused_by_name(settings, match):
    with pytest.raises(ValueError, match=match):
        ResidualRule.from_config(settings)


def test_tv_charge_is_the_voltage_total_variation_over_u_max():
    rule = ResidualRule(scale=1.0, tv_weight=0.5)
    np.testing.assert_allclose(rule.tv_charge(np.array([0.0, 2.0]), 5.0), [0.0, 0.5 * 2.0 / 5.0])


def test_training_reward_of_a_residual_step_is_the_mean_plant_reward_less_both_charges():
    """Hand sum over one agent step: the plant's rewards (the env's own, stepped with the same
    voltages) averaged, less change_weight * |dc| / scale and tv_weight * sum |dU| / u_max."""
    res = {**BASIS, "change_weight": 0.3, "tv_weight": 0.7}
    env = make_env("pma_gym/PMAJoint-v0", "thesis-7", 0.01, res)
    plain = gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7")
    env.reset(seed=0)
    plain.reset(seed=0)
    _, r0, *_ = env.step(np.full(1, -1.0))  # weight 0: the nominal controller, no change of c
    ctrl = FlatnessController("joint", knowledge="nominal", params=PMAParams(ms=0.75))
    basis = FlatnessController("joint", poles=(-35.0,) * 3, knowledge="nominal", params=PMAParams(ms=0.75))
    ctrl.reset(plain)
    basis.reset(plain)
    obs, info = plain.reset(seed=0)
    us, rs = [], []
    for k in range(20):  # the first agent step at weight 0, the second at weight 1
        un, ub = float(ctrl.act(obs, info)[0]), float(basis.act(obs, info)[0])
        u = np.float32(np.clip(un if k < 10 else ub, -5, 5))
        obs, r, *_, info = plain.step(np.array([u]))
        us.append(float(u))
        rs.append(r)
    _, r1, *_ = env.step(np.full(1, 1.0))
    tv0 = np.abs(np.diff(us[:10])).sum()  # the episode's first U is free
    tv1 = np.abs(np.diff(us[9:20])).sum()
    assert r0 == pytest.approx(np.mean(rs[:10]) - 0.7 * tv0 / 5.0, rel=1e-6)
    assert r1 == pytest.approx(np.mean(rs[10:]) - 0.3 * 1.0 - 0.7 * tv1 / 5.0, rel=1e-6)


def test_residual_step_holds_the_correction_clips_the_voltage_and_charges_by_hand():
    """Two plants, one agent step of three plant steps: c = scale * a, U = clip(U_nom + c, +-u_max)
    as float32, reward = mean - change_weight * |dc| / scale - tv_weight * sum |dU| / u_max."""
    step = ResidualStep(ResidualRule(scale=2.0, change_weight=0.5, tv_weight=0.25), 2, 4.0, 3, 1e-3)
    assert step.period == pytest.approx(3e-3)
    step.end()
    step.act([0.25, -1.0])  # c = 0.5 V and -2 V
    got = [step.voltage(np.array(u), 0.0) for u in ([1.0, -1.0], [1.25, -3.0], [3.75, -1.5])]
    np.testing.assert_array_equal(got, np.array([[1.5, -3.0], [1.75, -4.0], [4.0, -3.5]], dtype=np.float32))
    assert got[0].dtype == np.float32
    # tv: the episode's first U free; 0.25 + 2.25 and 1.0 + 0.5
    np.testing.assert_allclose(step.reward(np.array([1.0, 2.0])),
                               [1.0 - 0.5 * 0.5 / 2 - 0.25 * 2.5 / 4, 2.0 - 0.5 * 2.0 / 2 - 0.25 * 1.5 / 4])


def test_residual_step_after_an_end_restarts_without_a_correction_and_charges_no_voltage_change():
    """A plant whose episode ended (inside the hold, or at its last step) counts no voltage until
    the next action, and the next episode's first voltage is free of the total-variation charge."""
    step = ResidualStep(ResidualRule(scale=1.0, tv_weight=1.0), 2, 5.0, 2, 1e-3)
    step.end()
    step.act([1.0, 1.0])
    step.voltage(np.zeros(2))
    step.end([1])  # plant 1 ended after one plant step: the rest of its hold is the nominal alone
    np.testing.assert_array_equal(step.voltage(np.array([0.5, 3.0])), np.array([1.5, 3.0], dtype=np.float32))
    np.testing.assert_allclose(step.reward(np.zeros(2)), [-0.5 / 5.0, 0.0])
    step.end([0])  # plant 0 ended at the hold's last step
    step.act([0.0, 0.0])
    step.voltage(np.array([2.0, 2.0]))
    np.testing.assert_array_equal(step.tv, [0.0, 0.0])


def test_basis_rule_blends_the_two_controllers_voltages():
    rule = ResidualRule.from_config({"scale": 2.0, "basis": -35.0})
    assert rule.basis == (-35.0, -35.0, -35.0) and rule.n_extra == 3
    # U = U_nom + (c / scale) * (U_basis - U_nom): 1 + 0.5 * 2 = 2; c = 0 is the nominal voltage
    np.testing.assert_allclose(rule.voltage(np.array([1.0, 1.0, -0.5]), np.array([1.0, 0.0, -2.0]), 2.0),
                               [2.0, 1.0, -2.5])
    np.testing.assert_allclose(rule.extra_obs(1.0, 1.0, 5.0, 2.0), [0.2, 0.4, 0.5])
    assert ResidualRule(scale=1.0).voltage(1.0, 0.25, 3.0) == 1.25  # no basis: du plays no part


def test_basis_rule_maps_the_action_onto_a_weight_between_the_controllers():
    rule = ResidualRule(scale=1.0, basis=(-35.0,) * 3)
    np.testing.assert_array_equal(rule.next_correction(0.3, np.array([-2.0, -1.0, 0.0, 0.5, 1.0]), 0.01),
                                  [0.0, 0.0, 0.5, 0.75, 1.0])
    rate = ResidualRule(scale=1.0, rate=20.0, basis=(-35.0,) * 3)  # at most 0.2 per 10 ms, within [0, 1]
    np.testing.assert_allclose(rate.next_correction(np.array([0.1, 0.9]), np.array([-1.0, 1.0]), 0.01),
                               [0.0, 1.0])


@pytest.mark.parametrize("action, poles", [(1.0, (-35.0,) * 3), (-1.0, (-25.0,) * 3)],
                         ids=["full-weight-is-the-basis", "zero-weight-is-the-nominal"])
def test_basis_rule_at_a_held_weight_is_a_flatness_controller(action, poles):
    """Weight 1 is the flatness controller with the basis poles, weight 0 the nominal one."""
    env = make_env("pma_gym/PMAJoint-v0", "thesis-7", 0.01, BASIS)
    env.reset(seed=0)
    assert env.observation_space.shape == (12,)
    ys, done = [], False
    while not done:
        obs, _, te, tr, info = env.step(np.full(1, action))
        ys.append(info["y"])
        done = te or tr
    ref = rollout(gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7"),
                  FlatnessController("joint", poles=poles, knowledge="nominal", params=PMAParams(ms=0.75)))
    np.testing.assert_allclose(np.array(ys), ref.y[10::10], rtol=0, atol=1e-12)


def test_rate_rule_inside_the_deadband_is_the_nominal_flatness_controller():
    env = make_env("pma_gym/PMAJoint-v0", "thesis-7", 0.01, RATE)
    env.reset(seed=0)
    assert env.observation_space.shape == (11,)
    ys, done = [], False
    while not done:
        obs, _, te, tr, info = env.step(np.full(1, 0.09))
        assert obs[-1] == 0.0  # the correction stays 0
        ys.append(info["y"])
        done = te or tr
    ref = rollout(gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7"),
                  FlatnessController("joint", knowledge="nominal", params=PMAParams(ms=0.75)))
    np.testing.assert_array_equal(np.array(ys), ref.y[10::10])


@pytest.mark.parametrize("residual", [DIRECT, RATE, BAND, BASIS], ids=["direct", "rate", "band", "basis"])
def test_batched_residual_env_steps_as_the_single_env_wrapper(residual):
    """The same actions give the same observations, rewards and episode ends as SB3's
    DummyVecEnv over ResidualWrapper envs, up to the first end (after it the batched env runs
    the rest of the hold in the next episode, as its docstring says)."""
    n = 4
    batched = make_residual_vec_env("pma_gym/PMAJoint-v0", n, residual, seed=3, scenario="random")
    single = make_vec_env(lambda: make_env("pma_gym/PMAJoint-v0", "random", 0.01, residual), n_envs=n, seed=3)
    assert batched.observation_space == single.observation_space
    ob, os_ = batched.reset(), single.reset()
    np.testing.assert_allclose(ob, os_, rtol=0, atol=1e-6)
    rng = np.random.default_rng(0)
    ended = False
    for _ in range(901):  # an episode is 900 agent steps
        a = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        ob, rb, db, ib = batched.step(a)
        os_, rs, ds, is_ = single.step(a)
        np.testing.assert_array_equal(db, ds)
        np.testing.assert_allclose(rb, rs, rtol=1e-5, atol=1e-9)
        for i in np.flatnonzero(ds):
            np.testing.assert_allclose(ib[i]["terminal_observation"], is_[i]["terminal_observation"],
                                       atol=1e-6)
            assert ib[i]["TimeLimit.truncated"] == is_[i]["TimeLimit.truncated"]
        if ds.any():
            ended = True
            break
        np.testing.assert_allclose(ob, os_, rtol=0, atol=1e-6)
    assert ended  # by termination, or by the time limit: the end was compared
