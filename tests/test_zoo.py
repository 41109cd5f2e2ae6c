"""rl-zoo3 trains on the project's hyperparameters (train/hyperparams/zoo/, train/zoo.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

pytest.importorskip("rl_zoo3")

import pma_gym  # noqa: E402,F401
from train import zoo  # noqa: E402
from train.config import ALGOS  # noqa: E402
from train.zoo import ENV_IDS  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("algo", ALGOS)
def test_zoo_files_are_current(algo):
    table = yaml.safe_load((zoo.ZOO / f"{algo}.yml").read_text())
    assert set(table) == set(ENV_IDS)
    for env in ENV_IDS:
        assert table[env] == zoo.to_zoo(algo, env), "rerun `python -m train.zoo`"
    kw = table["pma_gym/PMAJoint-v0"]["env_kwargs"]
    assert (kw["dt"], kw["substeps"]) == (0.01, 10)  # 10 ms agent step, 1 ms integration


def test_training_scenarios_wrapper_draws_the_training_ranges():
    env = zoo.TrainingScenarios(gym.make("pma_gym/PMAJoint-v0", dt=0.01, substeps=10),
                                reference_range=[0.9, 1.0], ps=[202650.0, 506625.0])
    for seed in range(3):
        env.reset(seed=seed)
        lo, hi = env.unwrapped.scenario.reference.bounds()
        assert 0.9 <= lo <= hi <= 1.0
    env.reset(options={"scenario": "thesis-6"})  # the caller's choice wins
    assert env.unwrapped.scenario.name == "thesis-6"


@pytest.mark.slow
def test_rl_zoo3_train_runs_2048_steps(tmp_path):
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "pma_gym/PMAJoint-v0",
           "--gym-packages", "pma_gym", "--conf-file", "train/hyperparams/zoo/ppo.yml", "-n", "2048",
           "--log-folder", str(tmp_path), "--eval-freq", "1024", "--eval-episodes", "1", "--seed", "0",
           "--hyperparams", "n_envs:2", "n_steps:512"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH"))
                                                       if p), "OMP_NUM_THREADS": "1"}
    res = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]
    run = tmp_path / "ppo" / "pma_gym-PMAJoint-v0_1"
    assert (run / "pma_gym-PMAJoint-v0.zip").is_file() and (run / "evaluations.npz").is_file()
    text = (run / "pma_gym-PMAJoint-v0" / "config.yml").read_text()  # rl-zoo3's OrderedDict dump
    cfg = dict(yaml.load(text, Loader=yaml.UnsafeLoader))
    assert cfg["n_envs"] == 2 and cfg["env_kwargs"]["substeps"] == 10
