"""The benchmark's scenario suite, aggregation, tables and command.

The metric definitions themselves are tested in test_metrics.py; here: held-out scenarios have the
magnitudes they are specified with, the aggregation over seeds and the best-per-column marking give
hand-computed values, and the command writes its files.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pma_gym.apps.benchmark import (
    DEFAULT_SCENARIOS,
    aggregate,
    best_per_column,
    markdown,
    resolve,
    run_benchmark,
    scenario_names,
    seeded,
)
from pma_gym.params import ATM
from pma_gym.scenarios import HELD_OUT, nominal_params


def test_default_suite_is_thesis_2_to_15_plus_held_out():
    assert DEFAULT_SCENARIOS[:14] == tuple(f"thesis-{k}" for k in range(2, 16))
    assert set(DEFAULT_SCENARIOS[14:]) == set(HELD_OUT)
    with pytest.raises(ValueError, match="valid names"):
        scenario_names(["thesis-99"])


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_mismatch_scenarios_are_20_to_30_percent_off_nominal_with_no_step(seed):
    for name, lo, hi in (("mismatch-mass-heavy", 0.75 * 1.2, 0.75 * 1.3),
                         ("mismatch-mass-light", 0.75 * 0.7, 0.75 * 0.8)):
        sc = resolve(name, seed)
        assert lo <= sc.params["ms"] <= hi and sc.schedule == ()
        assert nominal_params(sc).ms == 0.75  # the nominal controller keeps the design value
    high = resolve("mismatch-ps-high", seed)
    assert 1.2 * 3 * ATM <= high.params["ps"] <= 1.3 * 3 * ATM
    assert resolve("mismatch-ps-low", seed).params["ps"] == pytest.approx(0.8 * 3 * ATM)
    assert nominal_params(high).ps == pytest.approx(3 * ATM)


def test_sticky_steps_are_small_and_sticky():
    sc = resolve("sticky-steps", 4)
    t = np.linspace(0, 9, 9001)
    y = sc.reference(t)[0]
    assert sc.friction == "karnopp" and sc.params["F_thr"] >= 0.8
    steps = np.diff(y[::1500])  # one sample per 1.5 s plateau
    assert np.all(np.abs(steps[1:]) <= 0.03 + 1e-12) and np.all(np.abs(steps[1:]) >= 0.01 - 1e-12)


def test_thesis_scenarios_do_not_depend_on_the_seed_held_out_ones_do():
    assert not seeded("thesis-6") and resolve("thesis-6", 0) is resolve("thesis-6", 5)
    assert seeded("mismatch-mass-heavy")
    assert resolve("mismatch-mass-heavy", 0).params == resolve("mismatch-mass-heavy", 0).params
    assert resolve("mismatch-mass-heavy", 0).params != resolve("mismatch-mass-heavy", 1).params


def test_nominal_params_of_thesis_scenarios_are_their_initial_values():
    assert nominal_params(resolve("thesis-2", 0)).ms == 1.5
    assert nominal_params(resolve("thesis-8", 0)).ps == pytest.approx(3 * ATM)


ROWS = [  # hand-built runs: two policies, one scenario, three seeds
    dict(policy=p, scenario="s", plant="joint", m=m)
    for p, m in (("a", 1.0), ("a", 2.0), ("a", 6.0), ("b", 0.5), ("b", math.nan), ("b", 1.5))
]


def test_aggregate_mean_std_and_finite_count():
    agg = aggregate(ROWS, ["m"])
    mean, std, n = agg[("a", "s")]["m"]
    assert (mean, n) == (3.0, 3) and std == pytest.approx(math.sqrt(14 / 3))  # (4+1+9)/3
    assert agg[("b", "s")]["m"] == (1.0, 0.5, 2)  # the NaN run is left out of the mean, counted out of n
    assert agg[("b", "s")]["runs"][2] == 3


def test_best_per_column_marks_the_lowest_and_ties():
    agg = aggregate(ROWS, ["m"])
    assert best_per_column(agg, ["a", "b"], "s", "m") == {"b"}
    assert best_per_column(agg, ["a", "b"], "s", "m", lower=False) == {"a"}
    tie = aggregate([dict(policy="a", scenario="s", m=1.0), dict(policy="b", scenario="s", m=1.0)], ["m"])
    assert best_per_column(tie, ["a", "b"], "s", "m") == {"a", "b"}


def test_markdown_bolds_the_best_and_states_the_control_period():
    rows = [dict(policy="oracle", scenario="thesis-6", plant="joint", **{"rms_error_from_0.5s": 0.02}),
            dict(policy="agent", scenario="thesis-6", plant="joint", **{"rms_error_from_0.5s": 0.05})]
    md = markdown(rows, {"oracle": 0.001, "agent": 0.01}, [0])
    assert "| oracle | 1 ms | **0.02** |" in md
    assert "| agent | 10 ms | 0.05 |" in md


def test_benchmark_runs_baselines_once_on_thesis_and_per_seed_on_held_out():
    rows, kept = run_benchmark(["flatness-oracle", "pid"], ["thesis-6", "mismatch-mass-heavy"], [0, 1],
                               keep="thesis-6", progress=False)
    count = {(r["policy"], r["scenario"]): 0 for r in rows}
    for r in rows:
        count[(r["policy"], r["scenario"])] += 1
    assert count == {("flatness-oracle", "thesis-6"): 1, ("pid", "thesis-6"): 1,
                     ("flatness-oracle", "mismatch-mass-heavy"): 2, ("pid", "mismatch-mass-heavy"): 2}
    assert set(kept) == {"flatness-oracle", "pid"}
    oracle = next(r for r in rows if r["policy"] == "flatness-oracle" and r["scenario"] == "thesis-6")
    # docs/model.md 3.3 (independent re-implementation): exp 6 onset 0.25 s, peak error 0.13 rad at the
    # reduction
    assert oracle["onset_time"] == pytest.approx(0.25, abs=0.03)
    assert abs(oracle["peak_error_1"]) == pytest.approx(0.13, abs=0.02)
    assert oracle["terminated"] == 0.0


def test_command_writes_csv_markdown_and_plots(tmp_path):
    import argparse

    from pma_gym.apps.benchmark import register

    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    args = parser.parse_args(["benchmark", "--quick", "--baselines", "flatness-nominal", "--out",
                              str(tmp_path), "--no-progress", "--plot-scenario", "thesis-6"])
    assert args.func(args) == 0
    for f in ("runs.csv", "summary.csv", "benchmark.md", "trajectories_thesis-6.png", "rms_by_scenario.png"):
        assert (tmp_path / f).stat().st_size > 0, f


def test_targets_report_ratios_to_oracle_and_nominal():
    from pma_gym.apps.benchmark import targets

    key = "rms_error_from_0.5s"
    rows = [dict(policy=p, scenario=s, plant="joint", **{key: v}) for p, s, v in (
        ("flatness-oracle", "thesis-6", 0.01), ("flatness-oracle", "thesis-7", 0.02),
        ("agent", "thesis-6", 0.03), ("agent", "thesis-7", 0.02),
        ("flatness-nominal", "mismatch-mass-heavy", 0.008), ("agent", "mismatch-mass-heavy", 0.004))]
    md = targets(rows)
    # 0.03/0.01 and 0.02/0.02; pooled (0.03 + 0.02)/(0.01 + 0.02) = 1.67
    assert "| agent | 3.00 | 1.00 | 3.00 | 2.00 | 1.67 | no |" in md
    assert "| agent | 0.50 | 0.50 | 0.50 | 0.50 | yes |" in md
