"""The training sampler's array draws against its documented ranges and frequencies, and the
batched env's resets from them against the ``Scenario`` objects the same rows describe.

The expected distributions come from ``RandomScenario``'s and ``random_smooth``'s docstrings
(uniform, log-uniform, one third each, ...), checked with scipy's Kolmogorov-Smirnov and
chi-square tests at p > 1e-4 on a few thousand draws, each from its own seeded generator.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from pma_gym.envs.vector import PMAVectorEnv
from pma_gym.envs.vector_reference import BatchedReference
from pma_gym.model import fast
from pma_gym.params import ATM, PMAParams
from pma_gym.scenarios import HoldableRandomScenario, RandomScenario, holding_pressure

N = 4000
P_MIN = 1e-4


def _draws(sampler, n=N, first=0):
    return sampler.draw([np.random.default_rng(first + k) for k in range(n)])


def _uniform_ok(x, low, high):
    x = np.asarray(x).ravel()
    assert np.all((low <= x) & (x <= high)), (x.min(), x.max(), low, high)
    assert stats.kstest(x, stats.uniform(low, high - low).cdf).pvalue > P_MIN


def _frequencies_ok(observed, probabilities):
    observed = np.asarray(observed, dtype=float)
    expected = np.asarray(probabilities) * observed.sum()
    assert stats.chisquare(observed, expected).pvalue > P_MIN


@pytest.fixture(scope="module")
def joint():
    return _draws(RandomScenario(plant="joint"))


def test_initial_parameters_are_uniform_in_their_ranges(joint):
    _uniform_ok(joint.params["ms"], 0.5, 1.0)  # the joint's default mass range
    _uniform_ok(np.log(joint.params["zdot_thr"]), math.log(1e-5), math.log(1e-3))  # log-uniform
    _uniform_ok(joint.params["F_thr"], 0.1, 1.0)
    length = _draws(RandomScenario(plant="length"), 1000)
    _uniform_ok(length.params["ms"], 0.5, 1.5)


def test_parameter_steps_count_kind_time_and_value(joint):
    finite = np.isfinite(joint.step_t)
    counts = finite.sum(axis=1)
    _frequencies_ok(np.bincount(counts, minlength=4), [0.25] * 4)  # 0..max_steps = 3, uniform
    with np.errstate(invalid="ignore"):  # inf - inf in the unused slots
        assert np.all(np.diff(joint.step_t, axis=1)[finite[:, 1:]] > 0)  # sorted, strictly
    assert np.all(finite[:, :-1] >= finite[:, 1:])  # the unused slots (inf) come last
    # the sorted times of n uniforms pooled are uniform themselves
    _uniform_ok(joint.step_t[finite], 0.5, 9.0)
    which = np.array(joint.step_param)[joint.step_which[finite]]
    _frequencies_ok([np.sum(which == p) for p in ("ms", "ps", "T")], [1 / 3] * 3)
    values = joint.step_value[finite]
    _uniform_ok(values[which == "ms"], 0.5, 1.0)
    _uniform_ok(values[which == "ps"], 2.5 * ATM, 5.0 * ATM)
    _uniform_ok(values[which == "T"], 288.0, 318.0)


def test_reference_sinusoid_and_set_points(joint):
    ref, (lo, hi) = joint.reference, (0.8, 1.3)  # the joint's reference range, rad
    span = hi - lo
    amp = ref.sine[:, 1]
    _uniform_ok(amp / span, 0.0, 0.15)
    _uniform_ok(ref.sine[:, 2] / (2 * math.pi), 0.25, 1.0)  # frequency, Hz
    _uniform_ok(ref.sine[:, 3], 0.0, 2 * math.pi)  # phase
    assert np.all(ref.sine[:, 0] == 0.0)
    # the first set point is uniform in [lo + amp, hi - amp]
    _uniform_ok((ref.level - lo - amp) / (span - 2 * amp), 0.0, 1.0)
    # 0..3 changes drawn uniformly, the first always starts before 9 s: a quarter have none
    changes = ref.active.sum(axis=1)
    assert changes.max() <= 3
    _frequencies_ok([np.sum(changes == 0), np.sum(changes > 0)], [0.25, 0.75])
    steps = ref.steps[ref.active]
    _uniform_ok(steps[:, 3], 0.2, 1.0)  # ramps, s
    assert np.all(steps[:, 0] == 0.0) and np.all(steps[:, 2] >= 0.5) and np.all(steps[:, 2] < 9.0)
    for k in np.flatnonzero(changes >= 2)[:200]:  # a change starts >= 0.5 s after the last one ended
        s = ref.steps[k, ref.active[k]]
        assert np.all(s[1:, 2] - (s[:-1, 2] + s[:-1, 3]) >= 0.5)


def test_every_draw_is_a_valid_scenario_in_the_reference_range(joint):
    t = np.linspace(0.0, 9.0, 901)
    for k in range(0, N, 40):
        sc = joint.scenario(k)  # Scenario validates parameters, schedule, z_init and reference
        y = sc.reference(t)[0]
        assert np.all((0.8 <= y) & (y <= 1.3))
        assert sc.z_init == pytest.approx(0.1 * (math.cos(y[0] / 2) - 1) + 0.079, rel=1e-12)  # eq. 4.43


def test_holdable_draws_can_hold_their_reference():
    s = HoldableRandomScenario(plant="joint", ps=(2 * ATM, 5 * ATM), margin=1.15)
    d = _draws(s, 300)
    for k in range(len(d)):
        sc = d.scenario(k)
        lo, hi = sc.reference.bounds()
        masses = [sc.params["ms"]] + [st.changes["ms"] for st in sc.schedule if "ms" in st.changes]
        need = 1.15 * holding_pressure("joint", np.linspace(lo, hi, 9), max(masses))
        assert sc.params["ps"] >= max(need, 3 * ATM) * (1 - 1e-12)
        assert all(st.changes["ps"] >= need * (1 - 1e-12) for st in sc.schedule if "ps" in st.changes)


def test_sample_is_the_first_row_of_draw():
    s = RandomScenario(plant="length")
    a = s.sample(np.random.default_rng(11))
    b = s.draw([np.random.default_rng(11)]).scenario(0)
    assert a == b


def test_batched_reference_of_the_arrays_equals_the_objects(joint):
    rows = np.arange(0, 64)
    br = BatchedReference(len(rows))
    br.set_terms(np.arange(len(rows)), _take(joint.reference, rows))
    t = np.linspace(0.0, 9.0, len(rows))
    got = br(t)
    for j, k in enumerate(rows):
        want = [float(v) for v in joint.reference.reference(int(k))(t[j])]
        np.testing.assert_allclose(got[:, j], want, rtol=1e-12, atol=1e-15)


def _take(terms, rows):
    from dataclasses import replace

    return replace(terms, level=terms.level[rows], steps=terms.steps[rows], active=terms.active[rows],
                   sine=terms.sine[rows])


def test_batched_env_runs_the_drawn_scenarios_parameter_steps():
    # a short duration puts the steps into the first second; zero voltage, 10 ms steps
    sampler = RandomScenario(plant="joint", duration=1.0, max_steps=3)
    env = PMAVectorEnv(16, plant="joint", scenario=sampler, dt=0.01, substeps=10)
    _, info = env.reset(seed=0)
    scenarios = env.get_attr("scenario")
    assert any(len(sc.schedule) == 3 for sc in scenarios)
    running = np.ones(16, dtype=bool)  # until the first episode ends
    for _ in range(99):
        _, _, term, trunc, info = env.step(np.zeros((16, 1)))
        running &= ~(term | trunc)
        for i, sc in enumerate(scenarios):
            if not running[i]:
                continue
            want = sc.initial_params()
            for st in sc.schedule:  # a step acts from its time on (the info at t shows it)
                if st.t <= info["t"][i] + 1e-9:
                    want = want.with_changes(**st.changes)
            for name in ("ms", "ps", "T", "zdot_thr", "F_thr"):
                assert info["params"][name][i] == pytest.approx(getattr(want, name), rel=1e-12), (i, name)
    assert running.sum() >= 8
    assert env.get_attr("params")[0].ms == info["params"]["ms"][0]


def test_drawn_start_outside_the_envs_working_range_is_a_clear_error():
    # the length plant's references reach 0.056 m; with z_min = 0.06 m most draws start below it
    env = PMAVectorEnv(8, plant="length", scenario="random", params={"z_min": 0.06})
    with pytest.raises(ValueError, match=r"scenario 'random' drew z_init = .* working range"):
        env.reset(seed=0)


@pytest.mark.parametrize("changes", [
    {"ms": [0.6, 0.7, 0.8]}, {"ms": [0.6, 0.7, 0.8], "ps": [2.6e5, 3e5, 4e5]},
    {"T": [290.0, 300.0, 310.0], "F_thr": [0.2, 0.3, 0.4]},
])
def test_drawn_parameter_columns_are_the_packed_parameter_sets(changes):
    # the derived constants a1..a10 and z_upper follow the changed fields, as a PMAParams' do
    table = fast.param_table(PMAParams(), 3, {k: np.array(v) for k, v in changes.items()})
    for k in range(3):
        want = fast.pack_params(PMAParams(**{name: v[k] for name, v in changes.items()}))
        np.testing.assert_allclose(table[:, k], want, rtol=1e-15, atol=0)
