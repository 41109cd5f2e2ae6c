"""pma_gym.envs.vector_reference: N references evaluated at once equal each reference on its own.

The facts are the scalar references of ``pma_gym.references``, each called with its env's time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pma_gym.envs.vector_reference import BatchedReference, flatten
from pma_gym.references import Constant, Reference, Sinusoid, SmoothStep, Sum, random_smooth
from pma_gym.scenarios import HELD_OUT, THESIS_SCENARIOS


class Ramp(Reference):
    """A reference of a class the batched evaluator does not know: y = a + b*t."""

    def __init__(self, a: float, b: float) -> None:
        self.a, self.b = a, b

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return self.a + self.b * t, self.b + 0 * t, 0 * t, 0 * t

    def bounds(self):
        return -math.inf, math.inf


def one_by_one(refs: list[Reference], t: np.ndarray) -> np.ndarray:
    """The scalar references, each at its own env's time: array (4, N)."""
    return np.array([[float(v) for v in ref(float(ti))] for ref, ti in zip(refs, t, strict=True)]).T


def mixed_references(seed: int = 0) -> list[Reference]:
    rng = np.random.default_rng(seed)
    refs: list[Reference] = [random_smooth(rng, 0.8, 1.3, 9.0) for _ in range(12)]
    refs += [THESIS_SCENARIOS[k].reference for k in ("thesis-2", "thesis-3", "thesis-7", "thesis-8")]
    refs += [HELD_OUT["sticky-steps"].sample(rng).reference]
    refs += [Sum((SmoothStep(0.0, 0.01, t0=1.0, duration=0.5), Constant(1.0), Sinusoid(0.0, 0.1, 2.0)))]
    refs += [Ramp(1.0, 0.01), Sinusoid(np.array(1.0), 0.1, 3.0)]
    return refs


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_values_equal_each_reference_at_its_own_time(seed):
    refs = mixed_references(seed)
    batched = BatchedReference(len(refs))
    for i, ref in enumerate(refs):
        batched.set(i, ref)
    rng = np.random.default_rng(100 + seed)
    for _ in range(20):
        t = rng.uniform(0.0, 9.0, len(refs))
        got = batched(t)
        assert got.shape == (4, len(refs))
        np.testing.assert_allclose(got, one_by_one(refs, t), rtol=1e-12, atol=1e-12)


def test_constant_set_points_are_exact_and_not_evaluated_per_call():
    refs = [Constant(0.06), Constant(0.9), Sum((Constant(0.5), Constant(0.25)))]
    batched = BatchedReference(3)
    for i, ref in enumerate(refs):
        batched.set(i, ref)
    got = batched(np.array([0.0, 3.0, 7.5]))
    assert got[0].tolist() == [0.06, 0.9, 0.75] and not np.any(got[1:])
    assert batched.dynamic.size == 0  # nothing time-dependent to evaluate


def test_changing_one_env_reference_changes_only_that_env():
    refs = mixed_references(3)
    batched = BatchedReference(len(refs))
    for i, ref in enumerate(refs):
        batched.set(i, ref)
    t = np.linspace(0.1, 8.9, len(refs))
    batched(t)
    new = Sinusoid(1.1, 0.2, math.pi)  # thesis joint sinusoid
    refs[4] = new
    batched.set(4, new)
    np.testing.assert_allclose(batched(t), one_by_one(refs, t), rtol=1e-12, atol=1e-12)
    refs[4] = Constant(1.0)  # and back to a set point: no time-dependent term left for env 4
    batched.set(4, refs[4])
    np.testing.assert_allclose(batched(t), one_by_one(refs, t), rtol=1e-12, atol=1e-12)


def test_flatten_unrolls_sums_and_leaves_unknown_parts_to_the_one_by_one_path():
    step = SmoothStep(0.0, 0.02, t0=1.0, duration=0.3)
    assert flatten(Sum((Constant(1.0), Sum((step, Sinusoid(0.0, 0.1, 1.0)))))) == [
        Constant(1.0), step, Sinusoid(0.0, 0.1, 1.0)]
    assert flatten(Sum((Constant(1.0), Ramp(0.0, 1.0)))) is None
    assert flatten(Sinusoid(np.array([1.0, 2.0]), 0.1, 1.0)) is None  # array parameters


def test_some_rows_alone_are_those_rows_of_the_full_call_exactly():
    refs = mixed_references(3)
    batched = BatchedReference(len(refs))
    for i, ref in enumerate(refs):
        batched.set(i, ref)
    t = np.random.default_rng(7).uniform(0.0, 9.0, len(refs))
    full = batched(t)
    for rows in (np.array([0, 5, 13, 16]), np.array([len(refs) - 1]), np.arange(len(refs))[::-2]):
        assert np.array_equal(batched(t, rows), full[:, rows])


def test_one_env_on_a_time_grid_equals_each_reference_and_the_batched_call():
    """``grid`` (the single env's reference, a chunk of its time grid at once) gives env i's
    reference at each time of the grid: that reference's own values, and exactly what the batched
    call gives env i at that time."""
    refs = mixed_references(4)
    batched = BatchedReference(len(refs))
    for i, ref in enumerate(refs):
        batched.set(i, ref)
    t = np.arange(0, 9001, 37) * 1e-3
    for i, ref in enumerate(refs):
        got = batched.grid(i, t)
        assert got.shape == (4, t.size)
        own = np.array([[float(v) for v in ref(float(ti))] for ti in t]).T
        np.testing.assert_allclose(got, own, rtol=1e-12, atol=1e-12)
        if flatten(ref) is not None:  # the batched call runs these as arrays too: the same floats
            for j in (0, 17, t.size - 1):
                times = np.full(len(refs), t[j])
                assert np.array_equal(got[:, j], batched(times)[:, i])


def test_steps_before_their_start_or_without_change_are_their_start_exactly():
    """A smooth step is flat before t0 (septic smoothstep: 0 with all derivatives at 0) and when
    end = start; the batched sum skips evaluating it there, and must give the same bits."""
    refs = [Sum((Constant(0.06), SmoothStep(0.0, 0.004, t0=1.0, duration=0.5),
                 SmoothStep(0.0, -0.002, 3.0, 1.0))),
            Sum((Constant(1.0), SmoothStep(0.01, 0.01, t0=0.0, duration=0.5))),
            Sum((Constant(0.9), SmoothStep(0.0, 0.2, t0=0.2, duration=1.0)))]  # ramping at t = 0.7
    batched = BatchedReference(len(refs))
    for i, ref in enumerate(refs):
        batched.set(i, ref)
    t = np.array([0.5, 0.7, 0.7])
    got, want = batched(t), one_by_one(refs, t)
    assert np.array_equal(got[:, :2], want[:, :2])  # flat: bit for bit
    assert got[1:, :2].tolist() == [[0.0, 0.0]] * 3
    np.testing.assert_allclose(got[:, 2], want[:, 2], rtol=1e-12, atol=1e-12)  # the ramp, evaluated
    assert np.array_equal(batched(t, np.array([1, 2])), got[:, 1:])
