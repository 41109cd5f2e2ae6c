"""The antagonistic joint's MIMO PID (docs/model.md 11.9): it holds a step within the band its
gains predict, starts bumpless on the reference, and names a bad gain."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.antagonist_pid import TUNED, AntagonistPID
from pma_gym.antagonist_runs import BAR, Run, simulate
from pma_gym.model import antagonist as ant
from pma_gym.params import PMAParams
from pma_gym.references import Constant, SmoothStep

P, J = PMAParams(), ant.AntagonistParams()


def slowest_rate(theta: float, p_bar: float) -> float:
    """The slowest decay rate [1/s] of the angle loop linearised at rest at theta, by hand: with
    ideal pressure loops the command dp moves the torque by c = r (A1 + A2)/2 per Pa, so
    J e''' + (b + c kd) e'' + (S + m g l_c cos theta + c kp) e' + c ki e = 0."""
    z1, z2 = J.z_n - J.r * theta, J.z_n + J.r * theta
    a1, a2 = (P.a10 * z**2 - P.a8 for z in (z1, z2))
    # the static gauge pressures: a1 g1 - a2 g2 = gravity torque / r - K (z1 - z2), g1 + g2 = 2 p_bar
    rhs = J.m * P.g * J.l_c * np.sin(theta) / J.r - P.K * (z1 - z2)
    g1 = (rhs + a2 * 2 * p_bar) / (a1 + a2)
    g2 = 2 * p_bar - g1
    stiffness = J.r**2 * (2 * P.a10 * z1 * g1 + P.K + 2 * P.a10 * z2 * g2 + P.K)
    c = J.r * (a1 + a2) / 2
    poly = [J.J, J.b + c * TUNED["kd"], stiffness + J.m * P.g * J.l_c * np.cos(theta) + c * TUNED["kp"],
            c * TUNED["ki"]]
    roots = np.roots(poly)
    assert np.all(roots.real < 0)
    return float(-roots.real.max())


def test_pid_holds_a_step_within_the_band_its_gains_give():
    alpha = slowest_rate(0.8, 0.8 * BAR)
    settle = 6.0 / alpha  # e^-6 of the start: 2.5e-3 of the 0.8 rad step (2 mrad)
    run = Run("step", 0.75 + settle + 0.5, SmoothStep(0.0, 0.8, 0.25, 0.5), Constant(0.8 * BAR))
    trace = simulate([run], AntagonistPID(), P, J)
    err = np.abs(trace.theta[:, 0] - trace.theta_ref[:, 0])
    assert err[trace.t >= 0.75 + settle].max() < 2e-3  # rad, once the reference has stopped at 0.75 s
    assert np.isinf(trace.end[0])


def test_pid_starts_bumpless_on_the_reference():
    run = Run("held", 0.2, Constant(0.5), Constant(0.8 * BAR))
    trace = simulate([run], AntagonistPID(), P, J)
    assert np.abs(trace.theta[:, 0] - 0.5).max() < 1e-9
    assert np.abs(trace.u1).max() < 1e-6 and np.abs(trace.u2).max() < 1e-6


@pytest.mark.parametrize("kw, match", [({"kp": 0.0}, "kp = 0.0"), ({"kd": -1.0}, "kd = -1.0"),
                                       ({"kv": float("nan")}, "kv = nan"), ({"dt": 0}, "dt")])
def test_bad_pid_gain_is_named(kw, match):
    with pytest.raises(ValueError, match=match):
        AntagonistPID(**kw)
