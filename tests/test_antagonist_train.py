"""``pma-gym train`` on the antagonistic joint: plain PPO on its batched env (and on SB3's
DummyVecEnv), evaluation on episodes of its training sampler, a saved folder that
``train.agent.AgentPolicy`` loads and runs; residual agents are refused by name."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import pma_gym  # noqa: F401
from pma_gym.envs.antagonist import PMAAntagonistEnv
from pma_gym.scenarios.antagonist import ANTAGONIST_RUNS, FixedRuns

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
torch.set_num_threads(1)

ID = "pma_gym/PMAAntagonist-v0"
TINY = {"n_envs": 4, "n_steps": 256, "batch_size": 256, "n_epochs": 1,
        "policy_kwargs": {"net_arch": [16, 16]}, "eval_freq": 1024, "eval_episodes": 2,
        "checkpoint_freq": 100000}


@pytest.mark.parametrize("vec_env", ["batched", "dummy"])
def test_plain_ppo_trains_saves_and_the_agent_drives_both_valves(tmp_path, vec_env):
    from train.agent import AgentPolicy
    from train.train import run_training

    out = run_training("ppo", ID, tmp_path / "agent", timesteps=2048, seed=1, overrides=TINY,
                       progress_bar=False, vec_env=vec_env)
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["plant"] == "antagonist" and cfg["timesteps_done"] >= 2048
    assert cfg["vec_env_class"] == ("PMASB3VecEnv" if vec_env == "batched" else "DummyVecEnv")
    evals = np.load(out / "evaluations.npz")
    assert evals["results"].shape[1] == 2  # two held-out episodes per evaluation
    agent = AgentPolicy(out)
    env = PMAAntagonistEnv(scenario="antagonist-step")  # 1 ms steps; the agent holds each action 10 ms
    obs, info = env.reset(seed=0)
    agent.reset(env)
    actions = []
    for _ in range(30):
        u = agent.act(obs, info)
        actions.append(u)
        obs, _, terminated, truncated, info = env.step(u)
        assert not (terminated or truncated)
    actions = np.array(actions)
    assert actions.shape == (30, 2) and actions.dtype == np.float32
    assert np.all(np.abs(actions) <= 5.0)
    assert np.array_equal(actions[:10], np.repeat(actions[:1], 10, axis=0))  # held for one control period


def test_the_evaluation_set_is_drawn_once_from_the_training_sampler():
    from pma_gym.plants import PLANTS

    kind = PLANTS["antagonist"]
    sampler = kind.training_sampler()
    a, b = kind.evaluation_set(sampler, 3, 7), kind.evaluation_set(sampler, 3, 7)
    assert isinstance(a, FixedRuns) and [r.name for r in a.scenarios] == ["eval-0", "eval-1", "eval-2"]
    assert [r.theta for r in a.scenarios] == [r.theta for r in b.scenarios]  # the same seed, the same runs
    assert not set(r.name for r in a.scenarios) & set(ANTAGONIST_RUNS)  # never a benchmark run
    rng = np.random.default_rng(0)
    assert [a.sample(rng).name for _ in range(4)] == ["eval-0", "eval-1", "eval-2", "eval-0"]


def test_residual_agents_on_the_pair_are_refused_naming_the_plants_that_take_them(tmp_path):
    from train.config import load_hyperparams

    refused = r"'antagonist' is not supported by residual agents.*'length', 'joint'"
    with pytest.raises(ValueError, match=refused):
        load_hyperparams("ppo", ID, residual=True)


def test_the_train_cli_offers_the_pair_and_refuses_residual_on_it(tmp_path, capsys):
    from pma_gym.apps.cli import build_parser, main

    args = build_parser().parse_args(["train", "--algo", "ppo", "--env", ID, "--out", "x"])
    assert args.env == ID
    out = tmp_path / "agent"
    assert main(["train", "--algo", "ppo", "--env", ID, "--out", str(out), "--residual"]) == 2
    assert "'antagonist' is not supported by residual agents" in capsys.readouterr().err
    assert not out.exists()


def test_a_one_muscle_parameter_file_is_refused_on_the_pair(tmp_path, capsys):
    from pma_gym.apps.cli import main

    params = tmp_path / "params.yaml"
    params.write_text("ms: 0.8\n")
    out = tmp_path / "agent"
    assert main(["train", "--algo", "ppo", "--env", ID, "--out", str(out), "--params", str(params)]) == 2
    err = capsys.readouterr().err
    assert "'antagonist' is not supported by --params" in err and "'length', 'joint'" in err
    assert not out.exists()


def test_a_smooth_voltage_rule_is_refused_on_the_two_valves(tmp_path, capsys):
    from pma_gym.apps.cli import main

    out = tmp_path / "agent"
    args = ["train", "--algo", "ppo", "--env", ID, "--out", str(out), "--timesteps", "256",
            "--hp", "smooth={kind: slew, rate: 0.2}", "n_envs=2", "--no-progress"]
    assert main(args) == 2
    assert "smooth is for one valve" in capsys.readouterr().err and not out.exists()
