"""Agents with memory (RecurrentPPO, a frame stack) and sb3-contrib's TQC / CrossQ: each trains a few
hundred steps, and the benchmark's AgentPolicy acts as the trained model does on the training env.
An off-policy agent with a frame stack normalises the stacked observation (its replay buffer stores
what VecNormalize saw), the others stack normalised ones; SB3's wrappers are built in that order."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

pytest.importorskip("sb3_contrib")
torch.set_num_threads(1)

TINY = {
    "recurrentppo": {"n_envs": 2, "n_steps": 128, "batch_size": 64, "n_epochs": 1, "eval_freq": 256,
                     "policy_kwargs": {"net_arch": [16, 16], "lstm_hidden_size": 8}},
    "ppo": {"n_envs": 2, "n_steps": 128, "batch_size": 64, "n_epochs": 1, "eval_freq": 256, "frame_stack": 3,
            "policy_kwargs": {"net_arch": [16, 16]}},
    "tqc": {"learning_starts": 100, "batch_size": 32, "buffer_size": 2000, "eval_freq": 300,
            "policy_kwargs": {"net_arch": [16, 16], "n_quantiles": 5, "n_critics": 2}},
    "crossq": {"learning_starts": 100, "batch_size": 32, "buffer_size": 2000, "eval_freq": 300,
               "policy_kwargs": {"net_arch": {"pi": [16, 16], "qf": [32, 32]}}},
    "crossq+stack": {"learning_starts": 100, "batch_size": 32, "buffer_size": 2000, "eval_freq": 300,
                     "frame_stack": 3, "n_envs": 2,
                     "policy_kwargs": {"net_arch": {"pi": [16, 16], "qf": [32, 32]}}},
}


def _sb3_actions(out, algo: str, frame_stack: int, n: int) -> np.ndarray:
    """The saved model on the training env (dt = 10 ms) through SB3's own wrappers, written out."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize

    from train.algos import algo_class, stacks_before_normalising
    from train.norm import load_stats
    from train.wrappers import make_env

    stats = load_stats(out / "vecnormalize_best.json")  # SB3's VecNormalize, given the saved statistics
    venv = DummyVecEnv([lambda: make_env("pma_gym/PMAJoint-v0", "thesis-7")])
    stack_first = stacks_before_normalising(algo, frame_stack)
    if stack_first:
        venv = VecFrameStack(venv, frame_stack)
    venv = VecNormalize(venv, training=False, norm_obs=stats.norm_obs, norm_reward=False,
                        clip_obs=stats.clip_obs, epsilon=stats.epsilon)
    venv.obs_rms.mean, venv.obs_rms.var, venv.obs_rms.count = stats.obs_mean, stats.obs_var, stats.obs_count
    if frame_stack > 1 and not stack_first:
        venv = VecFrameStack(venv, frame_stack)
    model = algo_class(algo).load(str(out / "best_model.zip"), device="cpu")
    venv.seed(0)
    obs, state, start, acts = venv.reset(), None, np.array([True]), []
    for _ in range(n):
        a, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        acts.append(float(np.clip(a[0, 0], -1, 1)))
        obs, _, done, _ = venv.step(a)
        start = done
    return np.array(acts)


@pytest.mark.parametrize("case", list(TINY))
def test_memory_and_contrib_agents_train_and_act_as_in_training(tmp_path, case):
    from pma_gym.rollout import rollout
    from train.agent import AgentPolicy
    from train.train import run_training

    algo = case.split("+")[0]
    out = run_training(algo, "pma_gym/PMAJoint-v0", tmp_path / algo, timesteps=300, seed=2,
                       overrides={**TINY[case], "eval_episodes": 1, "checkpoint_freq": 100000},
                       progress_bar=False)
    pol = AgentPolicy(out)
    assert pol.algo == algo and pol.frame_stack == TINY[case].get("frame_stack", 1)
    traj = rollout(gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7", dt=1e-3), pol, seed=0)
    ours = traj.u[:-1][: 10 * 30 : 10] / 5.0  # up to 30 agent steps (an untrained agent may end sooner)
    assert len(ours) >= 5
    np.testing.assert_allclose(ours, _sb3_actions(out, algo, pol.frame_stack, len(ours)), atol=1e-4)
