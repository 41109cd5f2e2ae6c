"""The antagonist env uses the engine's one set of checks (reset options, actions, seeds) with its
own layout, four states and two valves; plus the batched env's reset mask and same-step autoreset."""

import numpy as np
import pytest

from pma_gym.envs.antagonist import PMAAntagonistVectorEnv
from pma_gym.envs.engine import check_actions, check_options, one_action, spread_seeds
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS

P = PMAParams()
BAR = 1e5
NAMES = PLANTS["antagonist"].state_names


def test_two_valve_actions_are_clipped_per_entry_and_non_finite_rows_are_named():
    u = check_actions([[7.0, -1.0], [0.5, -9.0]], 2, 5.0, size=2)
    assert u.tolist() == [[5.0, -1.0], [0.5, -5.0]]
    assert one_action(np.array([6.0, 1.0], dtype=np.float32), 5.0, 2).tolist() == [5.0, 1.0]
    with pytest.raises(ValueError, match=r"envs \[1\] are not finite.*2 finite voltages per env.*\(2, 2\)"):
        check_actions([[0.0, 0.0], [np.inf, 0.0]], 2, 5.0, size=2)
    with pytest.raises(ValueError, match=r"shape \(3,\).*2 finite voltages, shape \(2,\)"):
        one_action([1.0, 2.0, 3.0], 5.0, 2)
    # one valve: the one-muscle envs' shapes
    assert check_actions([[7.0], [-1.0]], 2, 5.0).shape == (2,) and one_action(2, 5.0) == 2.0


def test_a_state_option_has_the_kinds_layout():
    state = (0.1, 0.0, P.p0 + BAR, P.p0 + 0.5 * BAR)
    _, opts = check_options({"state": state}, 3, batched=True, state_names=NAMES)
    assert opts["state"] == [state] * 3
    with pytest.raises(ValueError, match=r"must be \(theta, omega, p1, p2\) or one per env, shape \(3, 4\)"):
        check_options({"state": (1.0, 2.0, 3.0)}, 3, batched=True, state_names=NAMES)


def test_seeds_spread_as_gymnasiums_vector_envs():
    assert spread_seeds(7, 3) == [7, 8, 9] and spread_seeds(None, 2) == [None, None]
    assert spread_seeds([4, None], 2) == [4, None]
    with pytest.raises(ValueError, match="num_envs = 3"):
        spread_seeds([1, 2], 3)
    with pytest.raises(ValueError, match="seed = 1.5"):
        spread_seeds(1.5, 2)


def test_reset_mask_restarts_only_the_masked_envs():
    env = PMAAntagonistVectorEnv(2, scenario="antagonist-sine")
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros((2, 2)))
    _, info = env.reset(options={"reset_mask": np.array([True, False])})
    assert info["t"].tolist() == pytest.approx([0.0, 0.005])
    with pytest.raises(ValueError, match="reset_mask"):
        PMAAntagonistVectorEnv(2).reset(options={"reset_mask": np.array([True, False])})


def test_same_step_autoreset_returns_the_reset_observation_and_the_final_one():
    """A 2 s run at a 0.1 s step ends at step 20; next_step shows the reset one step later."""
    kw = dict(scenario="antagonist-step", dt=0.1, substeps=100)
    same = PMAAntagonistVectorEnv(1, autoreset_mode="same_step", **kw)
    nxt = PMAAntagonistVectorEnv(1, **kw)
    start, _ = same.reset(seed=0)
    nxt.reset(seed=0)
    for _ in range(20):
        obs, _, _, truncated, info = same.step(np.zeros((1, 2)))
        obs_n, _, _, truncated_n, _ = nxt.step(np.zeros((1, 2)))
    assert truncated.tolist() == truncated_n.tolist() == [True]
    np.testing.assert_array_equal(info["final_obs"], obs_n)
    np.testing.assert_array_equal(obs, start)
    assert info["t"].tolist() == [0.0]
    assert info["final_info"]["t"].tolist() == pytest.approx([2.0])
    with pytest.raises(ValueError, match="autoreset_mode"):
        PMAAntagonistVectorEnv(1, autoreset_mode="disabled")
