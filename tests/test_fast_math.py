"""The vectorisable power/log/exp of the numba kernels against numpy and IEEE pow's special values."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

numba = pytest.importorskip("numba")

from pma_gym.model import fast_math  # noqa: E402  (needs numba)


@numba.njit(error_model="numpy")
def _power_loop(x, a, out):  # the loop shape of the kernels: one call per element
    for i in range(x.shape[0]):
        out[i] = fast_math.power(x[i], a[i])


@numba.njit(error_model="numpy")
def _log_exp_sqrt(x, lo, ex, sq):
    for i in range(x.shape[0]):
        lo[i] = fast_math.log_two_part(x[i])[0]  # the rounded sum of the two parts
        ex[i] = fast_math.exp_in_range(math.log(x[i]))
        sq[i] = fast_math.sqrt(x[i])


def _power(x, a):
    x, a = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(a, dtype=float))
    out = np.empty(x.size)
    _power_loop(x.ravel().copy(), a.ravel().copy(), out)
    return out.reshape(x.shape)


def test_power_within_rounding_of_numpy_over_the_model_range() -> None:
    rng = np.random.default_rng(0)
    p = rng.uniform(1e3, 1e7, 20000)  # muscle pressures, Pa, and more
    r = rng.uniform(0.5, 1.0, 20000)  # pressure ratios of the physical valve
    for x in (p, r):
        for a in (2 / 1.4, 2.4 / 1.4, 1.4 / 0.4, 0.5, -1.3):
            got, want = _power(x, a), np.power(x, a)
            assert np.all(np.abs(got - want) <= 2 * np.spacing(want)), a  # within 2 ulp


def test_power_over_the_whole_double_range() -> None:
    rng = np.random.default_rng(1)
    x = np.exp(rng.uniform(-744.0, 709.0, 50000))  # subnormal to near overflow
    np.testing.assert_allclose(_power(x, 1.0), x, rtol=4e-16, atol=5e-324)
    got, want = _power(x, 0.5), np.sqrt(x)
    np.testing.assert_allclose(got, want, rtol=1e-15, atol=0)


def test_log_exp_sqrt_within_an_ulp() -> None:
    x = np.exp(np.random.default_rng(2).uniform(-700.0, 700.0, 20000))
    lo, ex, sq = np.empty_like(x), np.empty_like(x), np.empty_like(x)
    _log_exp_sqrt(x, lo, ex, sq)
    np.testing.assert_allclose(lo, np.log(x), rtol=2.3e-16, atol=0)
    np.testing.assert_allclose(ex, x, rtol=1e-13, atol=0)  # exp(log(x)): log's rounding, times |log x|
    np.testing.assert_array_equal(sq, np.sqrt(x))


SPECIAL_X = [0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 0.5, np.inf, -np.inf, np.nan, 1e-310, 5e-324, 1e300, -1e300]
SPECIAL_A = [0.0, 1.0, 2.0, 3.0, -1.0, -2.0, -3.0, 0.5, -0.5, 2 / 1.4, 400.0, -400.0, np.nan]


def test_power_special_values_as_ieee_pow() -> None:
    x, a = (v.ravel() for v in np.meshgrid(SPECIAL_X, SPECIAL_A))
    got = _power(x, a)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = np.power(x, a)
    same = (got == want) & (np.signbit(got) == np.signbit(want))
    close = np.isclose(got, want, rtol=1e-13, atol=0)
    both_nan = np.isnan(got) & np.isnan(want)
    bad = ~(same | close | both_nan)
    assert not bad.any(), list(zip(x[bad], a[bad], got[bad], want[bad], strict=True))


def test_hand_values() -> None:
    assert _power(2.0, 10.0) == pytest.approx(1024.0, rel=2.3e-16)
    assert _power(9.0, 0.5) == pytest.approx(3.0, rel=2.3e-16)
    assert _power(1e5, 2 / 1.4) == pytest.approx(1e5 ** (2 / 1.4), rel=4.5e-16)
    assert _power(-8.0, 3.0) == pytest.approx(-512.0, rel=2.3e-16)
    assert np.isnan(_power(-8.0, 1 / 3))


@numba.njit(error_model="numpy")
def _arccos_loop(x, out):
    for i in range(x.shape[0]):
        out[i] = fast_math.arccos(x[i])


def test_arccos_within_an_ulp_and_its_domain() -> None:
    x = np.concatenate([np.random.default_rng(3).uniform(-1.0, 1.0, 100000), np.linspace(-1, 1, 2001)])
    got = np.empty_like(x)
    _arccos_loop(x, got)
    assert np.all(np.abs(got - np.arccos(x)) <= np.spacing(np.arccos(x)))
    edge = np.array([1.0, -1.0, 0.0, 0.5, -0.5, 1.0 + 2.2e-16, -1.0 - 2.2e-16, np.nan, np.inf])
    out = np.empty_like(edge)
    _arccos_loop(edge, out)
    assert out[0] == 0.0 and out[1] == math.pi and out[2] == pytest.approx(math.pi / 2, rel=1e-16)
    assert out[3] == pytest.approx(math.pi / 3, rel=2.3e-16)
    assert out[4] == pytest.approx(2 * math.pi / 3, rel=2.3e-16)
    assert np.all(np.isnan(out[5:]))
