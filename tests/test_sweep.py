"""`pma-gym sweep` on the embedded Ray: a tiny search, a seed grid, a baseline tuning, and what
`pma-gym train` / `pma-gym benchmark` read back from the folder."""

from __future__ import annotations

import csv

import pytest
import yaml

pytest.importorskip("ray.tune")
pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

from baselines import specs as baseline_specs  # noqa: E402
from pma_gym.apps.cli import main  # noqa: E402
from train import sweep  # noqa: E402

TINY = ["n_envs=16", "n_steps=64", "batch_size=256", "eval_freq=1024", "eval_episodes=2",
        "checkpoint_freq=100000", "n_epochs=1"]


@pytest.fixture(scope="module")
def ray_local():
    import ray

    ray.shutdown()
    yield
    ray.shutdown()


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_hp_sweep_two_trials_and_train_reads_it(tmp_path, ray_local):
    out = tmp_path / "hp"
    assert main(["sweep", "--kind", "hp", "--name", "tiny", "--out", str(out), "--trials", "2",
                 "--timesteps", "2048", "--grace", "1024", "--verbose", "0", "--hp", *TINY]) == 0
    rows = _rows(out / "trials.csv")
    assert len(rows) == 2 and all(int(r["timesteps"]) >= 1024 for r in rows)
    best = yaml.safe_load((out / "best.yml").read_text())
    assert best["kind"] == "hp" and best["algo"] == "ppo" and best["trial"] in {r["trial"] for r in rows}
    space = sweep.load_space("ppo")
    lo, hi = space["learning_rate"]["loguniform"]
    assert lo <= best["overrides"]["learning_rate"] <= hi and best["overrides"]["n_envs"] == 16
    assert (out / "curves" / f"{best['trial']}.csv").is_file()
    # every trial's training folder is an agent folder; the sweep folder stands for them
    from pma_gym.apps.stats import expand_agents

    assert len(expand_agents([str(out)])) == 2
    # `pma-gym train --hp-from` starts from the best configuration
    assert sweep.hp_from(out, "ppo")["learning_rate"] == best["overrides"]["learning_rate"]
    with pytest.raises(ValueError, match="not sac"):
        sweep.hp_from(out, "sac")


@pytest.mark.slow
def test_trial_cut_before_its_first_evaluation_fails_with_a_reason_not_the_sweep(tmp_path, ray_local):
    """A trial that the wall-clock budget stops before any evaluation has no metric for Tune: it
    fails on its own, and a sweep with no trial left says why."""
    over = sweep.nest({k: yaml.safe_load(v) for k, v in (i.split("=") for i in TINY)})
    over["eval_freq"] = 10**9
    with pytest.raises(ValueError, match="no trial .* reported 'eval_reward'.*before its first evaluation"):
        sweep.run_sweep("seeds", "cut", tmp_path / "cut", seeds=[1], timesteps=1024, overrides=over,
                        verbose=0)
    rows = _rows(tmp_path / "cut" / "trials.csv")
    assert len(rows) == 1 and "before its first evaluation" in rows[0]["error"]


@pytest.mark.slow
def test_seed_sweep_is_one_trial_per_seed(tmp_path, ray_local):
    out = tmp_path / "seeds"
    sweep.run_sweep("seeds", "cfg", out, seeds=[3, 4], timesteps=1024, overrides=sweep.nest(
        {k: yaml.safe_load(v) for k, v in (i.split("=") for i in TINY)}), verbose=0)
    rows = _rows(out / "trials.csv")
    assert sorted(r["trial"] for r in rows) == ["cfg-seed3", "cfg-seed4"]
    for seed in (3, 4):
        cfg = yaml.safe_load((out / "trials" / f"cfg-seed{seed}" / "config.yml").read_text())
        assert cfg["seed"] == seed and cfg["hyperparams"]["n_steps"] == 64


@pytest.mark.slow
def test_baseline_sweep_is_read_by_the_benchmark(tmp_path, ray_local):
    out = tmp_path / "pid"
    sweep.run_sweep("baseline", "pid10", out, baseline="pid", control_period=0.01, trials=2, episodes=1,
                    verbose=0)
    best = yaml.safe_load((out / "best.yml").read_text())
    assert best["baseline"]["base"] == "pid" and len(best["baseline"]["gains"]) == 4
    c = baseline_specs.parse(str(out))
    assert c.control_period == pytest.approx(0.01) and c.gains == tuple(best["baseline"]["gains"])
    rows = _rows(out / "trials.csv")
    assert min(float(r["best_rms"]) for r in rows) == pytest.approx(best["value"])


def test_space_and_nesting(tmp_path):
    assert sweep.nest({"env_kwargs.rate_weight": 0.1, "gamma": 0.9}) == {
        "env_kwargs": {"rate_weight": 0.1}, "gamma": 0.9}
    assert sweep.merge({"a": {"x": 1, "y": 2}}, {"a": {"y": 3}}) == {"a": {"x": 1, "y": 3}}
    bad = tmp_path / "space.yml"
    bad.write_text("learning_rate: {normal: [0, 1]}\n")
    with pytest.raises(ValueError, match="loguniform"):
        sweep.load_space("ppo", bad)
    with pytest.raises(FileNotFoundError, match="not a finished"):
        sweep.load_best(tmp_path)
