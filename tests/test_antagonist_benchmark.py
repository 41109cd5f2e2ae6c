"""``pma-gym benchmark`` on the antagonistic joint's named runs: its flatness controllers, its PID
and an agent folder trained on it, beside a one-muscle scenario in the same call."""

from __future__ import annotations

import csv
import math

import pytest

from pma_gym.apps.benchmark import run_benchmark
from pma_gym.apps.cli import main


def test_the_pairs_baselines_run_its_named_runs():
    rows, _ = run_benchmark(["flatness-oracle", "flatness-nominal", "pid"], ["antagonist-step"], [0],
                            progress=False)
    by = {r["policy"]: r for r in rows}
    assert set(by) == {"flatness-oracle", "flatness-nominal", "pid"}
    assert all(r["plant"] == "antagonist" and r["terminated"] == 0.0 for r in rows)
    # SPEC 6.7: the oracle step, exact state at 1 ms, RMS <= 0.05 mrad (here from 0.5 s on)
    assert by["flatness-oracle"]["rms_error_from_0.5s"] <= 0.05e-3
    # the step run keeps Table 4.1 and the pair's defaults, which is what the nominal one believes
    assert by["flatness-nominal"]["rms_error_from_0.5s"] == by["flatness-oracle"]["rms_error_from_0.5s"]
    assert math.isfinite(by["pid"]["rms_error_from_0.5s"]) and by["pid"]["rms_u"] > 0
    assert math.isnan(by["pid"]["onset_time"])  # a one-muscle column


def test_the_cli_benchmarks_an_agent_trained_on_the_pair_beside_a_one_muscle_scenario(tmp_path):
    pytest.importorskip("stable_baselines3")
    from train.train import run_training

    tiny = {"n_envs": 4, "n_steps": 128, "batch_size": 256, "n_epochs": 1, "policy_kwargs": {"net_arch": [8]},
            "eval_freq": 512, "eval_episodes": 1, "checkpoint_freq": 100000}
    agent = run_training("ppo", "pma_gym/PMAAntagonist-v0", tmp_path / "pair-agent", timesteps=512, seed=0,
                         overrides=tiny, progress_bar=False)
    out = tmp_path / "bench"
    assert main(["benchmark", "--scenarios", "antagonist-step", "thesis-6", "--baselines", "pid", "--agent",
                 str(agent), "--seeds", "0", "--out", str(out), "--no-progress"]) == 0
    with open(out / "runs.csv") as f:
        runs = {(r["policy"], r["scenario"]) for r in csv.DictReader(f)}
    # the agent runs only on its plant; the PID of each plant on its own scenario
    assert runs == {("pid", "antagonist-step"), ("pair-agent", "antagonist-step"), ("pid", "thesis-6")}
    assert "**antagonist runs**" in (out / "benchmark.md").read_text()
    assert (out / "rms_by_scenario.png").stat().st_size > 0  # a panel per plant, the pair's too
