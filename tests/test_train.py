"""The training pipeline end to end: train a few steps, save, load, benchmark ."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pma_gym  # noqa: F401
from baselines import FlatnessController
from pma_gym.params import PMAParams
from pma_gym.rollout import rollout
from train.algos import algo_class
from train.config import load_hyperparams, parse_overrides, split
from train.wrappers import make_env

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
torch.set_num_threads(1)

TINY = {
    "ppo": {"n_envs": 2, "n_steps": 128, "batch_size": 64, "n_epochs": 1,
            "policy_kwargs": {"net_arch": [16, 16]}, "eval_freq": 256},
    "sac": {"learning_starts": 200, "batch_size": 32, "buffer_size": 2000,
            "policy_kwargs": {"net_arch": [16, 16]}, "eval_freq": 400},
    "td3": {"learning_starts": 200, "batch_size": 32, "buffer_size": 2000,
            "policy_kwargs": {"net_arch": [16, 16]}, "eval_freq": 400},
}
COMMON = {"eval_episodes": 1, "checkpoint_freq": 100000}


def _train(algo, out, residual=False, steps=600, tensorboard=False):
    from train.train import run_training

    return run_training(algo, "pma_gym/PMAJoint-v0", out, timesteps=steps, seed=3, residual=residual,
                        overrides={**TINY[algo], **COMMON}, progress_bar=False, tensorboard=tensorboard)


def test_overrides_parse_as_yaml():
    o = parse_overrides(["learning_rate=1e-4", "policy_kwargs={net_arch: [8, 8]}", "normalize=false"])
    assert o == {"learning_rate": 1e-4, "policy_kwargs": {"net_arch": [8, 8]}, "normalize": False}
    with pytest.raises(ValueError, match="key=value"):
        parse_overrides(["learning_rate"])


def test_hyperparams_resolve_in_order_yaml_residual_override():
    hp = load_hyperparams("sac", "pma_gym/PMAJoint-v0", {"batch_size": 7})
    assert hp["batch_size"] == 7 and "residual" not in hp
    pipe, algo = split(hp)
    assert "control_period" in pipe and "learning_rate" in algo and "scenario" not in algo
    res = load_hyperparams("sac", "pma_gym/PMAJoint-v0", residual=True)
    assert res["residual"]["nominal"] == {"ms": 0.75}
    with pytest.raises(ValueError, match="valid values"):
        load_hyperparams("a2c", "pma_gym/PMAJoint-v0")


def test_algo_names_map_to_the_sb3_classes_and_an_unknown_name_is_refused():
    import stable_baselines3 as sb3

    assert [algo_class(a) for a in ("ppo", "sac", "td3")] == [sb3.PPO, sb3.SAC, sb3.TD3]
    with pytest.raises(ValueError, match=r"'a2c'.*\['ppo', 'sac', 'td3', 'recurrentppo', 'tqc', 'crossq'\]"):
        algo_class("a2c")


def test_agent_env_refuses_a_control_period_that_is_no_multiple_of_the_1_ms_step():
    with pytest.raises(ValueError, match=r"control_period = 0\.0105 s .*multiple of the 0\.001 s step"):
        make_env("pma_gym/PMAJoint-v0", "thesis-6", control_period=0.0105)


def test_residual_wrapper_with_zero_action_is_the_nominal_flatness_controller():
    env = make_env("pma_gym/PMAJoint-v0", "thesis-7", 0.01, {"scale": 1.0, "nominal": {"ms": 0.75}})
    obs, info = env.reset(seed=0)
    assert env.observation_space.shape == (10,) and env.action_space.shape == (1,)
    ys = []
    done = False
    while not done:
        obs, r, te, tr, info = env.step(np.zeros(1))
        ys.append(info["y"])
        done = te or tr
    ref = rollout(gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7"),
                  FlatnessController("joint", knowledge="nominal", params=PMAParams(ms=0.75)))
    assert len(ys) == 900
    np.testing.assert_array_equal(np.array(ys), ref.y[10::10])


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_each_algorithm_trains_saves_loads_and_benchmarks(tmp_path, algo):
    from pma_gym.apps.benchmark import run_benchmark
    from train.agent import AgentPolicy

    out = _train(algo, tmp_path / algo, steps=600 if algo != "ppo" else 512, tensorboard=algo == "ppo")
    import yaml

    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["vec_env"] == "auto" and cfg["vec_env_class"] in ("PMASB3VecEnv", "DummyVecEnv")
    for f in ("model.zip", "config.yml", "vecnormalize.json", "best_model.zip", "vecnormalize_best.json"):
        assert (out / f).is_file(), f
    assert not list(out.glob("*.pkl"))  # nothing an agent folder's reader would unpickle
    assert (out / "tb").is_dir() == (algo == "ppo")
    pol = AgentPolicy(out)
    assert pol.control_period == 0.01 and pol.algo == algo
    rows, kept = run_benchmark([str(out)], ["thesis-6"], [0], keep="thesis-6", progress=False)
    assert len(rows) == 1 and rows[0]["control_period"] == 0.01
    assert rows[0]["policy"] == algo and set(kept) == {algo}
    tr = kept[algo]
    assert tr.t[1] == pytest.approx(1e-3)  # scored on the 1 ms grid
    n = (len(tr.u) - 1) // 10 * 10
    held = tr.u[:n].reshape(-1, 10)  # the voltage changes only every 10 ms
    assert np.all(held == held[:, :1])
    assert math.isfinite(rows[0]["rms_error"])


def test_residual_agent_acts_the_same_in_benchmark_as_in_training(tmp_path):
    from stable_baselines3.common.vec_env import VecNormalize  # noqa: F401 - pickled class

    from train.agent import AgentPolicy

    out = _train("sac", tmp_path / "res", residual=True, steps=500)
    pol = AgentPolicy(out, which="final")
    assert pol.residual is not None
    _acts_as_in_training(pol)


def _acts_as_in_training(pol):
    """The residual agent's outputs on thesis-7: the training-side wrapper env (actions from the same
    network and normalisation) against the benchmark-side 1 ms env with the policy holding its
    correction."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = make_env("pma_gym/PMAJoint-v0", "thesis-7", 0.01, pol.residual)
    norm = pol.norm.vec_normalize(DummyVecEnv([lambda: env]))  # the training's VecNormalize, restored
    obs, _ = env.reset(seed=0)
    ys = []
    for _ in range(100):
        a, _ = pol.model.predict(norm.normalize_obs(obs), deterministic=True)
        obs, _, te, tr, info = env.step(a)
        ys.append(info["y"])
        if te or tr:
            break
    traj = rollout(gym.make("pma_gym/PMAJoint-v0", scenario="thesis-7", dt=1e-3), pol, seed=0)
    np.testing.assert_allclose(np.array(ys), traj.y[10::10][: len(ys)], rtol=0, atol=1e-12)


def test_saved_agent_gives_identical_numbers_twice_and_other_seeds_differ(tmp_path):
    from pma_gym.apps.benchmark import run_benchmark

    out = _train("td3", tmp_path / "td3", steps=400)
    a, _ = run_benchmark([str(out)], ["mismatch-mass-heavy"], [5], progress=False)
    b, _ = run_benchmark([str(out)], ["mismatch-mass-heavy"], [5], progress=False)
    c, _ = run_benchmark([str(out)], ["mismatch-mass-heavy"], [6], progress=False)
    keys = ["rms_error", "rms_u", "total_variation_u", "stick_fraction"]
    assert [a[0][k] for k in keys] == [b[0][k] for k in keys]
    assert a[0]["rms_u"] != c[0]["rms_u"]  # the held-out scenario is drawn from the seed


def test_batched_vector_env_trains_an_agent_the_benchmark_loads(tmp_path):
    from pma_gym.apps.benchmark import run_benchmark
    from train.train import run_training

    out = run_training("ppo", "pma_gym/PMAJoint-v0", tmp_path / "b", timesteps=512, seed=1, vec_env="batched",
                       overrides={**TINY["ppo"], **COMMON, "n_envs": 4}, progress_bar=False)
    rows, _ = run_benchmark([str(out)], ["thesis-6"], [0], progress=False)
    assert rows[0]["policy"] == "b" and math.isfinite(rows[0]["rms_error"])


def test_agent_with_a_linear_schedule_and_the_absolute_error_reward_loads_and_benchmarks(tmp_path):
    """A lin_X learning rate is a lambda that SB3 cannot store: the benchmark still loads the agent."""
    from pma_gym.apps.benchmark import run_benchmark
    from train.train import run_training

    reward = {"error_weight": 0.0, "effort_weight": 0.0, "rate_weight": 1e-4, "abs_error_weight": 1.0,
              "termination_penalty": 1.0}
    out = run_training("ppo", "pma_gym/PMAJoint-v0", tmp_path / "lin", timesteps=512, seed=1,
                       vec_env="batched",
                       overrides={**TINY["ppo"], **COMMON, "n_envs": 4, "learning_rate": "lin_1e-3",
                                  "env_kwargs": reward}, progress_bar=False)
    rows, _ = run_benchmark([str(out)], ["thesis-6"], [0], progress=False)
    assert rows[0]["policy"] == "lin" and math.isfinite(rows[0]["rms_error"])


def test_residual_agent_with_a_rate_rule_trains_on_the_batched_env_and_acts_so_in_benchmark(tmp_path):
    from train.agent import AgentPolicy
    from train.train import run_training

    rate = {"scale": 1.0, "rate": 20.0, "deadband": 0.1, "nominal": {"ms": 0.75}}
    out = run_training("ppo", "pma_gym/PMAJoint-v0", tmp_path / "r", timesteps=512, seed=2, residual=True,
                       overrides={**TINY["ppo"], **COMMON, "n_envs": 4, "residual": rate,
                                  "checkpoint_freq": 256}, progress_bar=False)
    import yaml

    # a checkpoint every 256 steps (64 calls of 4 envs): model, JSON statistics, wall time
    progress = [line.split(",") for line in (out / "checkpoints" / "progress.csv").read_text().split()]
    assert [int(s) for s, _ in progress] == [256, 512]
    assert all(float(w) >= 0 for _, w in progress)
    for steps in (256, 512):
        assert (out / "checkpoints" / f"ppo_{steps}_steps.zip").is_file()
        assert (out / "checkpoints" / f"vecnormalize_{steps}_steps.json").is_file()
    assert not list((out / "checkpoints").glob("*.pkl"))

    assert yaml.safe_load((out / "config.yml").read_text())["vec_env_class"] == "ResidualVecEnv"
    _acts_as_in_training(AgentPolicy(out, which="final"))


def test_failed_training_leaves_no_output_folder(tmp_path):
    from train.train import run_training

    with pytest.raises(ValueError, match="vec_env"):  # fails inside, after the output folder is set up
        run_training("ppo", "pma_gym/PMAJoint-v0", tmp_path / "agent", timesteps=64, vec_env="nonsense",
                     overrides={**TINY["ppo"], **COMMON}, progress_bar=False)
    assert list(tmp_path.iterdir()) == []  # neither the folder nor its temporary sibling or lock


def test_wall_clock_callback_stops_once_its_budget_has_passed():
    import time

    from train.callbacks import WallClock

    now = time.time()
    assert WallClock(None, now - 1e6)._on_step()  # no budget: never stops
    assert WallClock(3600.0, now)._on_step()
    assert not WallClock(1.0, now - 2.0)._on_step()
