"""Baselines by name: the zero-order hold at the agents' period and tuned settings."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

import pma_gym  # noqa: F401
from baselines import PID, FlatnessController
from baselines import specs as baseline_specs
from pma_gym.scenarios import THESIS_SCENARIOS


def test_names():
    c = baseline_specs.parse("flatness-nominal@10ms")
    assert (c.base, c.label) == ("flatness-nominal", "flatness-nominal@10ms")
    assert c.control_period == pytest.approx(0.01)
    assert baseline_specs.parse("pid").control_period is None
    for bad in ("pid@2.5ms", "flatness@10ms", "ppo", "pid@0ms"):
        with pytest.raises(ValueError, match="not allowed|multiple"):
            baseline_specs.parse(bad)
    assert not baseline_specs.is_baseline("results/rl-benchmark/joint-ppo")
    assert baseline_specs.is_baseline("pid@3.5ms")  # so the benchmark reports the period, not a folder


def test_tuned_folder(tmp_path):
    (tmp_path / "best.yml").write_text(yaml.safe_dump(
        {"kind": "baseline", "baseline": {"base": "pid", "control_period": 0.01, "gains": [1, 2, 3, 4]}}))
    c = baseline_specs.parse(str(tmp_path))
    assert (c.base, c.gains, c.label) == ("pid", (1, 2, 3, 4), tmp_path.name)
    pol = baseline_specs.build(c, THESIS_SCENARIOS["thesis-6"])
    assert isinstance(pol, baseline_specs.HeldPolicy) and pol.policy.gains == (1, 2, 3, 4)


def _held_by_hand(ctrl, hold: int) -> tuple[np.ndarray, np.ndarray]:
    """The voltage recomputed every ``hold`` steps of the 1 ms env, written out."""
    env = gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7", dt=1e-3)
    obs, info = env.reset(seed=0)
    ctrl.reset(env.unwrapped)
    us, errs, k, done = [], [], 0, False
    while not done:
        if k % hold == 0:
            u = ctrl.act(obs, info)
        obs, _, te, tr, info = env.step(u)
        us.append(info["u"])
        errs.append(info["error"])
        k, done = k + 1, te or tr
    return np.array(us), np.array(errs)


@pytest.mark.parametrize("name", ["flatness-oracle@10ms", "pid@10ms"])
def test_zero_order_hold_matches_a_hand_loop(name):
    from pma_gym.rollout import rollout

    pol = baseline_specs.build(name, THESIS_SCENARIOS["thesis-7"])
    env = gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7", dt=1e-3)
    traj = rollout(env, pol, seed=0)
    ref = FlatnessController("joint") if name.startswith("flatness") else PID("joint", control_period=0.01)
    us, errs = _held_by_hand(ref, 10)
    np.testing.assert_allclose(traj.u[:-1], us, rtol=0, atol=1e-6)
    np.testing.assert_allclose(traj.error[1:], errs, rtol=0, atol=1e-9)
    assert np.all(us[:10] == us[0]) and us[10] != us[9]  # held for 10 steps, then a new voltage
