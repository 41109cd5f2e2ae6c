"""Metrics against hand-built trajectories whose values are known by construction."""

import math

import numpy as np
import pytest

from pma_gym import metrics
from pma_gym.rollout import Trajectory

DT = 0.01


def _traj(err, u=None, stick=None, step_times=(), terminated=False):
    n = len(err)
    t = np.arange(n) * DT
    u = np.zeros(n) if u is None else np.asarray(u, float)
    stick = np.zeros(n, bool) if stick is None else np.asarray(stick, bool)
    return Trajectory(t=t, y=np.asarray(err, float), y_ref=np.zeros(n), u=u, p=np.zeros(n),
                      z=np.zeros(n), stick=stick, reward=0.0, terminated=terminated,
                      termination_reason=None, scenario="hand", step_times=list(step_times))


def test_rms_and_total_variation():
    assert metrics.rms([3.0, -4.0]) == pytest.approx(math.sqrt(12.5))
    assert metrics.total_variation([0.0, 1.0, -1.0, -1.0, 2.0]) == pytest.approx(1 + 2 + 0 + 3)
    assert math.isnan(metrics.rms([]))


def test_onset_needs_the_error_to_stay_in_the_band():
    # 1.0 until t=0.5, a brief dip into the band at t=0.2..0.24 (shorter than hold), then 0.
    err = np.ones(101)
    err[20:25] = 0.0
    err[50:] = 0.0
    t = np.arange(101) * DT
    assert metrics.onset_time(t, err, band=0.1, hold=0.1) == pytest.approx(0.5)
    # with a hold shorter than the dip the dip counts
    assert metrics.onset_time(t, err, band=0.1, hold=0.03) == pytest.approx(0.2)
    assert math.isnan(metrics.onset_time(t, np.ones(101), band=0.1, hold=0.1))


def test_disturbance_peak_and_recovery():
    # settled from 0; at the step t=1.0 the error jumps to -0.5 at t=1.1, back to 0 from t=1.3
    n = 301
    err = np.zeros(n)
    err[100:111] = np.linspace(0.0, -0.5, 11)  # ramp to the peak at t = 1.1
    err[111:130] = -0.5  # first sample back at 0: t = 1.3
    tr = _traj(err, step_times=[1.0, 2.5])
    d = metrics.disturbance_response(tr.t, tr.error, [1.0, 2.5], band=0.1, hold=0.2)
    assert d[0]["peak_error"] == pytest.approx(-0.5)
    assert d[0]["peak_time"] == pytest.approx(1.1)
    assert d[0]["recovery_time"] == pytest.approx(0.3)  # back in the band at t = 1.3
    assert d[1]["peak_abs_error"] == 0.0 and d[1]["recovery_time"] == 0.0


def test_unrecovered_disturbance_is_nan():
    err = np.zeros(200)
    err[120:] = 1.0
    d = metrics.disturbance_response(np.arange(200) * DT, err, [1.0], band=0.1, hold=0.1)
    assert math.isnan(d[0]["recovery_time"])


def test_summarize_known_values():
    n = 601  # t = 0 .. 6 s
    err = np.zeros(n)
    err[:30] = 0.01  # onset 0.3 s
    err[200:220] = 0.005  # disturbance at 2.0, recovered at 2.2
    err[400] = 5e-5  # in-band hunting after settling, t = 4.0
    u = np.full(n, 1.0)
    u[300:] = -2.0  # mean |U| 1 before, 2 after the step at 3.0
    stick = np.arange(n) >= 450  # 151 of 601 samples
    tr = _traj(err, u=u, stick=stick, step_times=[2.0, 3.0])
    s = metrics.summarize(tr, band=1e-4, hold=0.1)
    assert s["onset_time"] == pytest.approx(0.3)
    assert s["peak_error_1"] == pytest.approx(0.005)
    assert s["peak_time_1"] == pytest.approx(2.0)
    assert s["recovery_time_1"] == pytest.approx(0.2)
    assert s["peak_error_2"] == pytest.approx(5e-5)  # largest |e| in [3, 6): the hunting sample
    assert s["recovery_time_2"] == 0.0
    assert s["settled_max_error"] == pytest.approx(5e-5)
    assert s["max_error_after_onset"] == pytest.approx(0.005)
    after = np.arange(n) >= 30
    assert s["rms_error_after_onset"] == pytest.approx(math.sqrt((20 * 0.005**2 + 5e-5**2) / after.sum()))
    assert s["rms_error"] == pytest.approx(math.sqrt((30 * 0.01**2 + 20 * 0.005**2 + 5e-5**2) / n))
    assert s["max_abs_u"] == 2.0
    assert s["total_variation_u"] == pytest.approx(3.0)
    assert s["rms_u"] == pytest.approx(math.sqrt((300 * 1 + 301 * 4) / n))
    assert s["mean_abs_u_seg_0"] == pytest.approx(1.0)  # [0, 2)
    assert s["mean_abs_u_seg_1"] == pytest.approx(1.0)  # [2, 3)
    assert s["mean_abs_u_seg_2"] == pytest.approx(2.0)  # [3, end]
    assert s["stick_fraction"] == pytest.approx(151 / n)
    assert s["terminated"] is False


def test_summarize_from_arrays_and_bad_input():
    s = metrics.summarize(t=[0.0, 1.0], error=[0.0, 0.0], u=[0.0, 0.0], terminated=True)
    assert s["onset_time"] == 0.0 and s["terminated"] is True
    with pytest.raises(ValueError, match="band"):
        metrics.summarize(t=[0.0], error=[0.0], u=[0.0], band=0.0)
    with pytest.raises(ValueError, match="Trajectory"):
        metrics.summarize()
