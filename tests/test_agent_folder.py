"""Loading an agent folder: nothing in it is unpickled, the normalisation statistics are numbers
(JSON) that normalise exactly as SB3's VecNormalize does, and every damaged or inconsistent folder
gives one line naming the file."""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")
torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parent.parent
# the smallest committed agent (PPO, normalised observations)
AGENT = ROOT / "results" / "rl-benchmark" / "joint-ppo"


class _Touch:
    """Unpickling this creates ``path``: a stand-in for a folder that runs code when loaded."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


def _copy(tmp_path: Path) -> Path:
    dst = tmp_path / "agent"
    shutil.copytree(AGENT, dst)
    return dst


def _poison_zip(src: Path, dst: Path, marker: Path) -> None:
    """``src`` with every cloudpickled entry of its JSON replaced by one that touches ``marker``."""
    import cloudpickle

    evil = base64.b64encode(cloudpickle.dumps(_Touch(marker))).decode()
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            raw = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(raw)
                for entry in data.values():
                    if isinstance(entry, dict) and ":serialized:" in entry:
                        entry[":serialized:"] = evil
                raw = json.dumps(data).encode()
            zout.writestr(item, raw)


def test_zip_is_loaded_without_unpickling_and_acts_as_sb3s_own_load(tmp_path):
    from stable_baselines3 import PPO

    from train.agent import load_config, load_model

    folder = _copy(tmp_path)
    marker = tmp_path / "code-ran"
    _poison_zip(AGENT / "best_model.zip", folder / "best_model.zip", marker)
    model = load_model(folder / "best_model.zip", "ppo", load_config(folder))
    assert not marker.exists()
    with pytest.raises(Exception):  # noqa: B017 - control: SB3's plain load does run the pickled code
        PPO.load(folder / "best_model.zip", device="cpu")
    assert marker.exists()
    # SB3's own load of the policy; the spaces and the rollout leftovers beside it are handed in,
    # since numpy 1 cannot unpickle what numpy 2 pickled there (the policy's weights are no pickle)
    beside = {"observation_space": model.observation_space, "action_space": model.action_space,
              "_last_obs": None, "_last_episode_starts": None, "_last_original_obs": None}
    ref = PPO.load(AGENT / "best_model.zip", device="cpu", custom_objects=beside)
    obs = np.random.default_rng(0).normal(size=(64, 9)).astype(np.float32)
    got, want = (m.predict(obs, deterministic=True)[0] for m in (model, ref))
    np.testing.assert_array_equal(got, want)


def test_json_statistics_normalise_as_vecnormalize_does(tmp_path):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from train.norm import load_pickle_stats, load_stats, save_stats

    vn = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), clip_obs=2.0)
    vn.reset()
    for _ in range(200):
        vn.step(np.random.default_rng(1).uniform(-2, 2, size=(1, 1)))
    save_stats(vn, tmp_path / "s.json")
    vn.save(str(tmp_path / "s.pkl"))
    obs = np.random.default_rng(2).normal(size=(32, 3)) * 3
    want = vn.normalize_obs(obs)  # SB3's own normalisation
    for st in (load_stats(tmp_path / "s.json"), load_pickle_stats(tmp_path / "s.pkl")):
        restored = st.vec_normalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
        np.testing.assert_array_equal(restored.normalize_obs(obs), want)  # the numbers round-trip exactly
        restored.reset()
        restored.step(np.zeros((1, 1)))
        np.testing.assert_array_equal(restored.obs_rms.mean, vn.obs_rms.mean)  # it does not train
    assert np.any(np.abs(want) == 2.0)  # the clip was exercised


def test_pickled_statistics_are_refused_unless_trusted(tmp_path):
    import pickle

    from train.agent import agent_files

    folder = _copy(tmp_path)
    marker = tmp_path / "code-ran"
    (folder / "vecnormalize_best.json").unlink()
    (folder / "vecnormalize_best.pkl").write_bytes(pickle.dumps(_Touch(marker)))
    with pytest.raises(ValueError, match=r"vecnormalize_best.pkl is a pickle .* --trust-pickle"):
        agent_files(folder)
    assert not marker.exists()
    with pytest.raises(ValueError, match="vecnormalize_best.pkl is not a readable VecNormalize pickle"):
        agent_files(folder, trust_pickle=True)  # opted in: it runs (and is no VecNormalize)
    assert marker.exists()


def _benchmark_agent(folder: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "pma_gym", "benchmark", "--agent", str(folder), "--quick",
                           "--no-plots", "--out", str(folder.parent / "bench")],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)


def _one_line(res: subprocess.CompletedProcess) -> str:
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("pma-gym benchmark: error:")
    return lines[0]


def test_missing_statistics_of_a_normalised_agent_are_refused(tmp_path):
    folder = _copy(tmp_path)
    (folder / "vecnormalize_best.json").unlink()
    line = _one_line(_benchmark_agent(folder))
    assert "vecnormalize_best.json" in line and "norm_obs" in line
    assert not (tmp_path / "bench").exists()


@pytest.mark.parametrize("name", ["vecnormalize_best.json", "best_model.zip"])
def test_truncated_files_are_named(tmp_path, name):
    folder = _copy(tmp_path)
    path = folder / name
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    line = _one_line(_benchmark_agent(folder))
    assert str(path) in line and "truncated or damaged" in line


def test_truncated_trusted_pickle_is_named(tmp_path):
    from train.agent import agent_files

    folder = _copy(tmp_path)
    (folder / "vecnormalize_best.json").unlink()
    (folder / "vecnormalize_best.pkl").write_bytes(b"\x80\x04\x95\x10\x00")  # a pickle cut off
    with pytest.raises(ValueError, match=r"vecnormalize_best.pkl is not a readable VecNormalize pickle"):
        agent_files(folder, trust_pickle=True)


def test_algo_not_matching_the_zip_is_one_line(tmp_path):
    folder = _copy(tmp_path)
    cfg = yaml.safe_load((folder / "config.yml").read_text())
    cfg["algo"] = "sac"
    (folder / "config.yml").write_text(yaml.safe_dump(cfg))
    line = _one_line(_benchmark_agent(folder))
    assert "holds a ppo policy" in line and "algo: sac" in line


def test_conversion_script_writes_json_beside_the_pickle(tmp_path):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from train.norm import load_stats, main

    vn = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    vn.reset()
    vn.step(np.zeros((1, 1)))
    vn.save(str(tmp_path / "vecnormalize_best.pkl"))
    assert main([str(tmp_path), "--remove"]) == 0
    assert not (tmp_path / "vecnormalize_best.pkl").exists()
    st = load_stats(tmp_path / "vecnormalize_best.json")
    np.testing.assert_array_equal(st.obs_mean, vn.obs_rms.mean)
    np.testing.assert_array_equal(st.obs_var, vn.obs_rms.var)
