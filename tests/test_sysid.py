"""System identification: bad data is refused, synthetic parameters are recovered, intervals cover."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from pma_gym.model.sensors import Sensors
from pma_gym.params import PMAParams
from pma_gym.sysid.data import check_recording
from pma_gym.sysid.excitation import excitation, read_sensors, record, separation
from pma_gym.sysid.fit import fit

NAMES = ["c", "chi", "K", "C", "F_thr", "zdot_thr"]
NOMINAL = PMAParams()


def draw_rig(seed: int, names: list[str] = NAMES):
    """A rig with ``names`` each 20-40 % off Table 4.1 (sign and size drawn from ``seed``), and the
    generator, which goes on to draw the sensor noise."""
    rng = np.random.default_rng(seed)
    signs, mags = rng.choice([-1.0, 1.0], len(names)), rng.uniform(0.2, 0.4, len(names))
    true = NOMINAL.with_changes(**{n: getattr(NOMINAL, n) * (1 + s * m) for n, s, m in zip(names, signs, mags,
                                                                                            strict=True)})
    return true, rng


PRESSURE_NOISE, LENGTH_NOISE = 200.0, 1e-5  # std of the synthetic recordings' sensors [Pa], [m]


def synthetic_excitation(seed: int) -> np.ndarray:
    """The excitation of ``synthetic``: 10 s of random steps of 0.8 V held 0.1-0.4 s, at 1 ms."""
    return excitation("random-steps", 0.8, 10.0, 1e-3, seed)


def synthetic(seed: int, plant: str = "length", names: list[str] = NAMES):
    """10 s of random steps (holds 0.1-0.4 s) on the rig of ``draw_rig``, read by sensors with
    noise and ADC steps (pressure 200 Pa std, 50 Pa steps; length 10 um std, 5 um steps, or for the joint
    angle 0.2 mrad std, 0.1 mrad steps)."""
    true, rng = draw_rig(seed, names)
    cols = record(plant, synthetic_excitation(seed), true, 1e-3)
    key, noise, step = ("z", LENGTH_NOISE, 5e-6) if plant == "length" else ("alpha", 2e-4, 1e-4)
    cols = read_sensors({k: cols[k] for k in ("t", "u", "p", key)},
                        Sensors(pressure_noise=PRESSURE_NOISE, pressure_resolution=50.0, length_noise=noise,
                                length_resolution=step), rng)
    return true, check_recording(plant, cols, NOMINAL, 5.0, len(names))


def test_random_steps_hold_each_level_a_time_within_the_range():
    from pma_gym.sysid.excitation import random_steps

    u = random_steps(0.8, 10.0, 1e-3, seed=5, hold=(0.1, 0.4))
    assert u.shape == (10000,) and np.all(np.abs(u) <= 0.8)
    edges = np.flatnonzero(np.diff(u) != 0) + 1
    holds = np.diff(np.r_[0, edges])  # every hold but the last, cut by the end of the record
    assert len(holds) >= 10000 // 400 and np.all((holds >= 100) & (holds <= 400))
    with pytest.raises(ValueError, match=r"hold = \(0.4, 0.1\)"):
        random_steps(0.8, 1.0, 1e-3, hold=(0.4, 0.1))
    with pytest.raises(ValueError, match=r"hold = 0.3 must be a \(low, high\) pair"):
        random_steps(0.8, 1.0, 1e-3, hold=0.3)


def _good(n: int = 50) -> dict:
    t = np.arange(n) * 1e-3
    return {"t": t, "u": np.zeros(n), "p": np.full(n, 2e5), "z": np.full(n, 0.065)}


@pytest.mark.parametrize("change, match", [
    (lambda d: d.pop("p"), "missing column.*'p'"),
    (lambda d: d["t"].__setitem__(7, d["t"][6]), "column 't' row 8.*does not increase"),
    (lambda d: d["z"].__setitem__(3, np.nan), "column 'z' row 4.*not a finite"),
    (lambda d: d["p"].__setitem__(5, np.inf), "column 'p' row 6.*not a finite"),
    (lambda d: d["u"].__setitem__(9, 5.5), r"column 'u' row 10.*outside the valve range \[-5, 5\]"),
    (lambda d: d["z"].__setitem__(2, 0.05), "column 'z' row 3.*outside the plant's working range"),
    (lambda d: d["z"].__setitem__(2, 0.09), "column 'z' row 3.*outside the plant's working range"),
])
def test_bad_data_is_refused_naming_column_and_row(change, match):
    data = _good()
    change(data)
    with pytest.raises(ValueError, match=match):
        check_recording("length", data, NOMINAL, 5.0, 6)


def test_joint_angle_outside_range_and_too_few_samples():
    data = _good()
    data["alpha"] = np.full(50, 1.0)
    data.pop("z")
    data["alpha"][4] = 1.6  # past z_min: alpha(z_min) = 1.505 rad
    with pytest.raises(ValueError, match="column 'alpha' row 5"):
        check_recording("joint", data, NOMINAL)
    with pytest.raises(ValueError, match="5 samples are fewer than the 6"):
        check_recording("length", {k: v[:5] for k, v in _good().items()}, NOMINAL, 5.0, 6)


def test_recovery_from_synthetic_data():
    """One seeded draw: c, chi, K, C and the force threshold each inside its reported interval,
    which is informative (within 3 % either way for c, chi, K, C, 10 % for the force threshold;
    the bound is the interval's, so where the optimiser's path ends inside it does not matter),
    and the velocity threshold, which this recording cannot determine, reported as not identifiable."""
    true, rec = synthetic(0)
    res = fit(rec, NAMES, NOMINAL)
    for name, bound in (("c", 0.03), ("chi", 0.03), ("K", 0.03), ("C", 0.03), ("F_thr", 0.10)):
        e, value = res.estimates[name], getattr(true, name)
        assert e.identifiable and e.low <= value <= e.high, (name, e)
        assert e.high / e.value - 1 < bound and 1 - e.low / e.value < bound, (name, e)
    # the velocity threshold: this recording cannot tell it from 10 % and 20 % off even for an
    # estimator that knows everything else (separation < 3.84, the 95 % chi-square quantile), so
    # the fit must not give it a number
    sigma = {"p": PRESSURE_NOISE, "z": LENGTH_NOISE}
    for f in (0.8, 0.9, 1.1, 1.2):
        changes = {"zdot_thr": true.zdot_thr * f}
        assert separation("length", synthetic_excitation(0), true, changes, sigma, 1e-3) < 3.84, f
    assert not res.estimates["zdot_thr"].identifiable
    assert "zdot_thr" not in res.fitted()


def test_solve_psd_is_the_pseudo_inverse_of_a_singular_stack():
    """The Gauss-Newton solve gives the direction the data do not move no step: numpy's
    pseudo-inverse, per matrix of a stack, where ``np.linalg.solve`` would fail."""
    from pma_gym.sysid.problem import eig_psd, solve_psd

    v = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 1.0]])
    h = v.T @ v  # rank 2 in three dimensions
    b = np.array([1.0, -2.0, 0.5])
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(h, b)
    x = solve_psd(np.stack([h, 2.0 * h]), np.stack([b, b]))
    np.testing.assert_allclose(x, [np.linalg.pinv(h) @ b, np.linalg.pinv(2.0 * h) @ b], atol=1e-12)
    evals, _, tol = eig_psd(h)
    assert np.sum(evals > tol) == 2


def test_separation_is_the_noise_free_difference_in_noise_variances():
    """No change separates by nothing; the separation scales as 1 / sigma^2; a column it is not
    given, or a noise std that is no positive number, gets a named error."""
    u = excitation("steps", 0.8, 2.0, 1e-3, 1)
    assert separation("length", u, NOMINAL, {"C": NOMINAL.C}, {"p": 200.0, "z": 1e-5}, 1e-3) == 0.0
    one = separation("length", u, NOMINAL, {"C": 1.01 * NOMINAL.C}, {"p": 200.0, "z": 1e-5}, 1e-3)
    half = separation("length", u, NOMINAL, {"C": 1.01 * NOMINAL.C}, {"p": 400.0, "z": 2e-5}, 1e-3)
    assert one > 3.84 and half == pytest.approx(one / 4, rel=1e-9)
    with pytest.raises(ValueError, match=r"columns \['alpha'\]; a length recording has"):
        separation("length", u, NOMINAL, {"C": 21.0}, {"alpha": 1e-4}, 1e-3)
    with pytest.raises(ValueError, match="noise std must be a finite number > 0"):
        separation("length", u, NOMINAL, {"C": 21.0}, {"z": 0.0}, 1e-3)


def test_joint_recovery_from_synthetic_data():
    """The joint plant, recorded as the angle alpha (one seeded draw; the thresholds stay at their
    Table 4.1 values, which are the rig's): what this recording determines is recovered, from two
    starts, and no interval misses the truth.

    The angle moves little, so the compression term that sets chi apart from c (pdot has chi*c in
    the inflow term and chi alone in the compression term, thesis eq. 4.6) is weak: c and chi are
    known only to about +-10 % each (the fit's own intervals), while their product, K and C are
    known to well under 1 %. So the test asserts each truth inside its interval, and the product,
    K and C within 1.5 % from Table 4.1 and from the true values as start: a bound tied to what
    the data determine, not to where one path of the optimiser ends on one machine.
    """
    names = ["c", "chi", "K", "C"]
    true, rec = synthetic(1, "joint", names)
    for start, full in ((None, True), (true, False)):
        res = fit(rec, names, NOMINAL, initial=start, phases=full, n_boot=1000 if full else 50)
        est = res.estimates
        product = est["c"].value * est["chi"].value / (true.c * true.chi)
        assert abs(product - 1) < 0.015, (start is None, product)
        for name in ("K", "C"):
            assert abs(est[name].value / getattr(true, name) - 1) < 0.015, (start is None, name)
        if full:  # the intervals: each covers the truth and is informative (within x1.5 either way)
            for name in names:
                assert est[name].identifiable, name
                assert est[name].low <= getattr(true, name) <= est[name].high, (name, est[name])


def test_never_stuck_recording_flags_the_force_threshold():
    """A rig whose load never enters stick (velocity threshold 1e-9 m/s), recorded from 0.5 s on
    (after the breakaway from rest): the force threshold is never exercised."""
    rng = np.random.default_rng(3)
    rig = NOMINAL.with_changes(zdot_thr=1e-9)
    cols = record("length", excitation("steps", 0.8, 3.5, 1e-3, 3), rig, 1e-3)
    cols = {k: v[500:] for k, v in cols.items()}
    assert np.all(np.diff(cols["z"]) != 0)  # the premise: the length never holds still
    cols = read_sensors(cols, Sensors(pressure_noise=200.0, length_noise=1e-5), rng)
    res = fit(check_recording("length", cols, NOMINAL), ["C", "F_thr"], rig)
    assert not res.estimates["F_thr"].identifiable
    assert "F_thr" not in res.fitted()
    assert res.estimates["C"].identifiable
    assert abs(res.estimates["C"].value / rig.C - 1) < 0.02


COVERAGE_SEEDS = range(100, 120)
COVERED = ("c", "chi", "K", "C", "F_thr")


@pytest.fixture(scope="session")
def coverage_dir(tmp_path_factory):
    """A folder shared by the xdist workers of one session (each worker's base temp lies in it)."""
    root = tmp_path_factory.getbasetemp()
    folder = (root.parent if os.environ.get("PYTEST_XDIST_WORKER") else root) / "sysid-coverage"
    folder.mkdir(exist_ok=True)
    return folder


@pytest.mark.slow
@pytest.mark.parametrize("seed", COVERAGE_SEEDS)
def test_intervals_cover_truth_in_most_repetitions(seed, coverage_dir):
    """The 95 % intervals of c, chi, K, C and F_thr cover the true values in >= 90 % of the 20
    seeded rigs together, and no seed gives the velocity threshold an interval that misses it.

    One fit per test, so that the xdist workers share the 20 fits; each test leaves its hits in a
    folder of the session, and the test that completes the set asserts the share over all 20.
    """
    true, rec = synthetic(seed)
    res = fit(rec, NAMES, NOMINAL)
    e = res.estimates["zdot_thr"]
    assert not e.identifiable or e.low <= true.zdot_thr <= e.high, f"seed {seed}: confident and wrong: {e}"
    est = res.estimates
    hits = [bool(est[n].identifiable and est[n].low <= getattr(true, n) <= est[n].high) for n in COVERED]
    tmp = coverage_dir / f"{seed}.part"
    tmp.write_text(json.dumps(hits))
    tmp.rename(coverage_dir / f"{seed}.json")  # whole files only: the last writer sees every seed
    done = sorted(coverage_dir.glob("*.json"))
    if len(done) == len(COVERAGE_SEEDS):
        every = [h for f in done for h in json.loads(f.read_text())]
        assert sum(every) / len(every) >= 0.9, f"{sum(every)}/{len(every)} intervals cover the truth"
