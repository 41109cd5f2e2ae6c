"""References: three derivatives against finite differences; smoothness; bounds."""

import dataclasses
import re
from typing import Any

import numpy as np
import pytest

from pma_gym.references import Constant, Reference, Sinusoid, SmoothStep, random_smooth

REFERENCES: dict[str, type[Reference]] = {
    "constant": Constant, "sinusoid": Sinusoid, "smooth_step": SmoothStep,
}


def make_reference(name: str, **kwargs: Any) -> Reference:
    """A reference by name and keyword arguments, each misuse a ValueError naming what is allowed."""
    if name not in REFERENCES:
        raise ValueError(f"unknown reference {name!r}; valid names are {sorted(REFERENCES)}")
    cls = REFERENCES[name]
    allowed = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ValueError(f"reference {name!r} has no argument(s) {unknown}; valid are {allowed}")
    try:
        return cls(**kwargs)
    except TypeError as exc:  # a required argument is missing
        raise ValueError(f"reference {name!r}: {exc}; arguments are {allowed}") from None


def raises(*fragments: str):
    """pytest.raises(ValueError) whose message contains every fragment (literally)."""
    return pytest.raises(ValueError, match="(?s)" + "".join(f"(?=.*{re.escape(f)})" for f in fragments))


def finite_differences(ref, t, h=1e-3):
    y = [ref(t + k * h)[0] for k in (-2, -1, 0, 1, 2)]
    d1 = (y[3] - y[1]) / (2 * h)
    d2 = (y[3] - 2 * y[2] + y[1]) / h**2
    d3 = (y[4] - 2 * y[3] + 2 * y[1] - y[0]) / (2 * h**3)
    return d1, d2, d3


@pytest.mark.parametrize(
    "ref",
    [Constant(0.06), Sinusoid(0.06, 0.004, np.pi), Sinusoid(1.1, 0.2, np.pi, 0.3),
     SmoothStep(0.06, 0.065, t0=0.2, duration=0.5)],
)
@pytest.mark.parametrize("t", [0.1, 0.35, 0.45, 0.6])
def test_derivatives_match_finite_differences(ref, t):
    _, d1, d2, d3 = ref(t)
    n1, n2, n3 = finite_differences(ref, t)
    assert d1 == pytest.approx(n1, rel=1e-4, abs=1e-8)
    assert d2 == pytest.approx(n2, rel=1e-3, abs=1e-6)
    assert d3 == pytest.approx(n3, rel=1e-2, abs=1e-4)


def test_smooth_step_is_c3_at_both_ends():
    ref = SmoothStep(1.0, 2.0, t0=1.0, duration=2.0)
    for t in (1.0, 3.0):
        before, after = ref(t - 1e-9), ref(t + 1e-9)
        np.testing.assert_allclose(before, after, atol=1e-6)
    y, d1, d2, d3 = ref(np.array([0.0, 1.0, 3.0, 4.0]))
    np.testing.assert_allclose(y, [1, 1, 2, 2])
    np.testing.assert_allclose([d1, d2, d3], 0.0, atol=1e-12)
    assert ref(2.0)[0] == pytest.approx(1.5)  # symmetric about the midpoint


def test_references_broadcast_over_batches():
    ref = Sinusoid(np.array([0.06, 0.065]), 0.002)
    y, *_ = ref(np.array([0.0, 0.5]))
    np.testing.assert_allclose(y, [0.06, 0.065 + 0.002])


@pytest.mark.parametrize("seed", range(20))
def test_random_smooth_stays_within_its_range(seed):
    rng = np.random.default_rng(seed)
    ref = random_smooth(rng, 0.8, 1.3, 9.0)
    y = ref(np.linspace(0, 9, 9001))[0]
    assert y.min() >= 0.8 - 1e-12 and y.max() <= 1.3 + 1e-12
    lo, hi = ref.bounds()
    assert 0.8 <= lo <= hi <= 1.3


def test_random_smooth_depends_on_the_seed():
    a = random_smooth(np.random.default_rng(1), 0.8, 1.3, 9.0)
    b = random_smooth(np.random.default_rng(2), 0.8, 1.3, 9.0)
    t = np.linspace(0, 9, 50)
    assert not np.allclose(a(t)[0], b(t)[0])


def test_make_reference_by_name():
    assert make_reference("constant", value=0.06)(0.0)[0] == 0.06
    with pytest.raises(ValueError, match=r"unknown reference 'square'.*constant"):
        make_reference("square")


def test_random_smooth_sine_ranges():
    # amplitude 0.4 of the 0.5 rad range at 0.5 Hz: 0.2 rad (the thesis joint sine's size), so the
    # set point lies in [1.0, 1.1], the swing is 0.4 rad peak to peak and the peak rate 0.2 * pi rad/s
    t = np.linspace(0.0, 4.0, 40001)
    for seed in range(5):
        ref = random_smooth(np.random.default_rng(seed), 0.8, 1.3, 9.0, n_changes=0,
                            sine_amplitude=(0.4, 0.4), sine_frequency=(0.5, 0.5))
        y, d1 = ref(t)[:2]
        assert y.max() - y.min() == pytest.approx(0.4, abs=1e-6)
        assert 1.0 - 1e-9 <= (y.max() + y.min()) / 2 <= 1.1 + 1e-9
        assert np.abs(d1).max() == pytest.approx(0.2 * np.pi, rel=1e-6)
    # at the largest amplitude, 0.5, the set point is the middle of the range
    ref = random_smooth(np.random.default_rng(0), 0.8, 1.3, 9.0, n_changes=0, sine_amplitude=(0.5, 0.5))
    y = ref(t)[0]
    assert (y.max() + y.min()) / 2 == pytest.approx(1.05, abs=1e-6)


@pytest.mark.parametrize("seed", range(10))
def test_random_smooth_wide_sines_stay_within_range(seed):
    ref = random_smooth(np.random.default_rng(seed), 0.85, 1.3, 9.0, sine_amplitude=(0.0, 0.45))
    y = ref(np.linspace(0, 9, 9001))[0]
    assert y.min() >= 0.85 - 1e-12 and y.max() <= 1.3 + 1e-12


@pytest.mark.parametrize("kw, bad", [
    ({"sine_amplitude": (0.0, 0.6)}, "0.6"), ({"sine_amplitude": (0.3, 0.1)}, "0.3"),
    ({"sine_frequency": (0.0, 1.0)}, "0.0"), ({"sine_frequency": (1.0, float("nan"))}, "nan"),
])
def test_random_smooth_bad_sine_ranges(kw, bad):
    name = next(iter(kw))
    with pytest.raises(ValueError, match=rf"random_smooth.{name} = .*{bad}.*not allowed"):
        random_smooth(np.random.default_rng(0), 0.8, 1.3, 9.0, **kw)


def test_make_reference_unknown_name():
    with raises("unknown reference", "'ramp'", "'constant'", "'sinusoid'", "'smooth_step'"):
        make_reference("ramp", value=1.0)


def test_make_reference_unknown_argument():
    with raises("'sinusoid'", "['frequency']", "'offset'", "'amplitude'", "'omega'"):
        make_reference("sinusoid", offset=0.06, amplitude=0.004, frequency=1.0)


def test_make_reference_missing_argument():
    with raises("'sinusoid'", "amplitude"):
        make_reference("sinusoid", offset=0.06)
