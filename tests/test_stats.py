"""Seed statistics (pma_gym.apps.stats) against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

metrics = pytest.importorskip("rliable.metrics")

from pma_gym.apps import stats  # noqa: E402


def _rows(table: dict[str, dict[str, float]]) -> list[dict]:
    return [{"policy": p, "scenario": s, stats.KEY: v} for p, d in table.items() for s, v in d.items()]


def test_iqm_is_the_mean_of_the_middle_half():
    # 1..8: the lowest two and highest two are trimmed, mean(3, 4, 5, 6) = 4.5
    assert stats.iqm(np.arange(1.0, 9.0).reshape(4, 2)) == pytest.approx(4.5)


def test_iqm_interval_brackets_and_degenerates_for_identical_runs():
    point, lo, hi = stats.iqm_interval(np.full((5, 3), 2.0))
    assert (point, lo, hi) == pytest.approx((2.0, 2.0, 2.0))
    point, lo, hi = stats.iqm_interval(np.arange(1.0, 9.0).reshape(4, 2))
    assert lo <= point <= hi and 1.0 <= lo and hi <= 8.0


def test_probability_of_improvement_by_hand():
    # pairs (x, y): (2,1) 1, (2,3) 0, (3,1) 1, (3,3) 0.5 -> 2.5 / 4
    p, lo, hi = stats.probability_of_improvement(np.array([[2.0], [3.0]]), np.array([[1.0], [3.0]]))
    assert p == pytest.approx(0.625)
    rng = np.random.default_rng(1)  # the same statistic as rliable's, also with ties and 3 tasks
    x, y = rng.integers(0, 4, (5, 3)).astype(float), rng.integers(0, 4, (2, 3)).astype(float)
    assert stats.improvement_probability(x, y) == pytest.approx(metrics.probability_of_improvement(x, y))
    assert 0.0 <= lo <= p <= hi <= 1.0


def test_matrix_score_and_ratio():
    rows = _rows({"flatness-nominal": {"a": 0.01, "b": 0.02}, "agent": {"a": 0.02, "b": 0.01}})
    np.testing.assert_allclose(stats.matrix(rows, ["agent"], ["a", "b"]), [[0.5, 2.0]])
    np.testing.assert_allclose(stats.matrix(rows, ["agent"], ["a", "b"], inverse=True), [[2.0, 0.5]])
    # two evaluation seeds of one pair are averaged before the ratio: (0.01 + 0.03) / 2 = 0.02
    rows += [{"policy": "agent", "scenario": "a", stats.KEY: 0.03}, {"policy": "agent", "scenario": "a",
                                                                      stats.KEY: -0.01 + 0.02}]
    assert stats.matrix(rows, ["agent"], ["a"], None)[0, 0] == pytest.approx(0.02)
    # a run that ended early scores 0 (ratio infinite), also where it has an RMS of the part it ran
    rows += [{"policy": "ended", "scenario": "a", stats.KEY: 0.001, "terminated": 1.0},
             {"policy": "ended", "scenario": "b", stats.KEY: float("nan"), "terminated": 0.0}]
    np.testing.assert_array_equal(stats.matrix(rows, ["ended"], ["a", "b"]), [[0.0, 0.0]])
    assert np.all(np.isinf(stats.matrix(rows, ["ended"], ["a", "b"], inverse=True)))
    with pytest.raises(ValueError, match="'other'"):
        stats.matrix(rows, ["other"], ["a"])


def test_per_task_intervals_mean_and_bounds():
    ci = stats.per_task_intervals(np.array([[1.0, 5.0], [3.0, 5.0]]))
    np.testing.assert_allclose(ci[0], [2.0, 5.0])
    assert 1.0 <= ci[1, 0] <= 2.0 <= ci[2, 0] <= 3.0
    np.testing.assert_allclose(ci[1:, 1], [5.0, 5.0])


def test_seed_groups_and_report(tmp_path):
    folders = []
    for name, lr in (("cfg-seed0", 1e-3), ("cfg-seed1", 1e-3), ("other", 3e-4)):
        d = tmp_path / name
        d.mkdir()
        cfg = {"algo": "ppo", "env_id": "pma_gym/PMAJoint-v0", "residual": False, "seed": len(folders),
               "hyperparams": {"learning_rate": lr}}
        (d / "config.yml").write_text(yaml.safe_dump(cfg))
        (d / "best_model.zip").write_bytes(b"")
        folders.append(str(d))
    groups = stats.seed_groups(folders)
    assert groups == {"cfg": ["cfg-seed0", "cfg-seed1"]}
    for name in ("cfg-final-seed0", "cfg-final-seed1"):  # the same settings, final models only
        d = tmp_path / name
        d.mkdir()
        (d / "config.yml").write_text((tmp_path / "cfg-seed0" / "config.yml").read_text())
        (d / "model.zip").write_bytes(b"")
    finals = [str(tmp_path / n) for n in ("cfg-final-seed0", "cfg-final-seed1")]
    assert stats.seed_groups(folders + finals) == {"cfg": ["cfg-seed0", "cfg-seed1"],
                                                   "cfg-final": ["cfg-final-seed0", "cfg-final-seed1"]}
    rows = _rows({"flatness-nominal": {"a": 0.01, "b": 0.01}, "flatness-oracle": {"a": 0.01, "b": 0.02},
                  "cfg-seed0": {"a": 0.02, "b": 0.01}, "cfg-seed1": {"a": 0.01, "b": 0.02}})
    md = stats.report(rows, groups, ["flatness-oracle", "flatness-nominal"], ["a", "b"], out=tmp_path)
    assert "### cfg (2 seeds" in md and "IQM of the ratio" in md
    # ratios of the four runs x tasks: 2, 1, 1, 2 -> IQM over the middle two = 1.5
    assert "| cfg | 2 | 1.5 [" in md
    assert (tmp_path / "performance_profile.png").is_file()


def test_benchmark_section_only_with_two_seeds_of_a_configuration(tmp_path):
    d = tmp_path / "agent-seed0"
    d.mkdir()
    (d / "config.yml").write_text(yaml.safe_dump({"algo": "ppo", "env_id": "pma_gym/PMAJoint-v0",
                                                  "residual": False, "hyperparams": {}}))
    (d / "best_model.zip").write_bytes(b"")
    rows = [{"policy": p, "scenario": "thesis-6", "plant": "joint", stats.KEY: 0.01}
            for p in ("flatness-nominal", "agent-seed0", "agent-seed1")]
    assert stats.section(rows, [str(d)]) == ""  # one seed: no statistics
    e = tmp_path / "agent-seed1"
    e.mkdir()
    for f in ("config.yml", "best_model.zip"):
        (e / f).write_bytes((d / f).read_bytes())
    md = stats.section(rows, [str(d), str(e)])
    assert "## Statistics over training seeds" in md and "### agent (2 seeds" in md
