"""Fitting plant parameters to a recording: multiple shooting with a batched Jacobian.

Method (why multiple shooting, not smoothing):

* The thesis plant is open-loop unstable (docs/model.md section 1.6), and the Karnopp law makes a trajectory
  depend discontinuously on the parameters (one stick decision more or less changes everything
  after it). One long open-loop simulation of the recording (single shooting) diverges from it
  for any parameters but the exact ones, and its cost is a jagged surface.
* So the recording is cut into short windows; each window is simulated open loop on the
  recorded voltage from its own start state, so an error grows for one window only and a wrong
  stick decision is forgotten at the next window. The start states (p, z, zdot) of the windows
  are fitted as nuisance parameters (variable projection: a damped Gauss-Newton on all windows
  at once inside every cost evaluation), started from local polynomial fits of the measured p
  and z: a single noisy sample is no good start state for an unstable plant, and the velocity
  is not measured. A window whose length is flat over its first 40 ms starts at rest (its
  velocity is not fitted: a free velocity would let the fit explain a stick phase as a
  balanced slip).
* Smoothing the stick test instead would fit a different model from the one the envs simulate
  (the data of a rig, and of the envs, have sharp stick phases), and bias the thresholds.
* Continuation: windows of 0.03, 0.06, then ``window`` (default 0.1) s. The shortest give a
  nearly convex cost from 20-40 % off; the last one the precision.
* Outlier windows: at the start of the last stage, a window whose cost (start state fitted)
  exceeds 10 times the median window's is left out (``Problem.flag_outliers``): a start-state
  fit caught in a wrong branch of the unstable, switching plant, which would otherwise weigh as
  much as hundreds of good windows.
* The Karnopp thresholds act through discrete stick decisions, so the cost is a staircase in
  them: before every stage each is moved to the best of a grid; after the smooth fit its value
  is the best point of its linearised profile (``intervals.linearised_profile``: start states refitted at
  every grid point, all in the same batches, and the other parameters moved by one Gauss-Newton
  step, so that they may make up for the threshold as a refit would), first over
  x1/max_spread ... x max_spread, then +-8 % about the best; the others are then refitted at
  the thresholds' values. A profile flat over the whole coarse grid marks the threshold as never
  exercised (unidentifiable).

Parameters are fitted as log-ratios to their nominal values (all unknowns of order one, and
positive by construction). ``scipy.optimize.least_squares`` gets ``jac=`` a callable that builds
the Jacobian from ONE batched simulation: every perturbed set (each parameter up and down, 1 %
in log, 5 % for F_thr; and each start-state component of all windows up and down at once:
window w's start state moves only window w's residuals, which gives the projection of the
variable-projection Jacobian) runs as plants of one batch.

Approximate 95 % intervals. The cost is no smooth likelihood: the stick decisions inside the
windows flip with tiny parameter changes (a 0.025 % change of K moves the cost by hundreds of
residual variances), so s^2 (J^T J)^-1 alone, conditioned on the thresholds, is too narrow. Each
interval combines three standard deviations, in log-ratio:

1. noise: the larger of s^2 (J^T J)^-1 (J the reduced Jacobian, start-state directions of
   every window projected out) and a bootstrap over windows (``intervals.window_bootstrap``): windows
   drawn with replacement, each replicate's thresholds the best points of its linearised
   profile and the others moved by the Gauss-Newton step of its weighted gradient at those
   thresholds. For the smooth parameters this is the cluster-robust (sandwich) covariance over
   windows, (J^T J)^-1 (sum_w J_w^T r_w r_w^T J_w) (J^T J)^-1, with the thresholds' own
   uncertainty carried into the others through the replicates;
2. window phase, for the smooth parameters: the fit repeated on windows shifted by a third and
   two thirds of a window (``phase_refit``: thresholds re-picked there, the others refitted),
   the rms of the two changes, added in quadrature (same data, other stick decisions inside
   the windows: the staircase part of the error, which the noise model and the linearised
   bootstrap do not see);
3. for a threshold, no phase term (its information is a few windows' stick decisions, which the
   bootstrap over windows redraws itself; on the 20 seeds of ``benchmarks/identify_recovery.py``
   the phase term only turned well-estimated force thresholds unidentifiable), but an interval
   of at least the profile interval (grid points within 3.84 residual variances) and the
   bootstrap's 2.5 ... 97.5 % range.
 A parameter whose reduced Jacobian column
vanishes (the Gauss-Newton matrices are inverted on their range only: a load that barely moves
leaves them singular), whose residuals move one way only (a kink of the cost: the stuck load of
such a recording starts to slip on one side, the data bound the parameter without measuring it),
or whose 95 % interval spans more than a factor ``max_spread`` (default 1.5: high/low), or a
threshold whose interval reaches the ends of its grid (x1/max_spread ... x max_spread), is
reported as unidentifiable instead of with a number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pma_gym.params import PMAParams
from pma_gym.sysid.data import Recording
from pma_gym.sysid.intervals import (
    Estimate,
    hessians,
    profile_cost,
    reduce_windows,
    smooth_estimates,
    threshold_estimate,
    unexercised,
    window_bootstrap,
)
from pma_gym.sysid.problem import FITTABLE, THRESHOLDS, FitSetup, Problem, scaled

__all__ = ["FITTABLE", "THRESHOLDS", "Estimate", "FitResult", "check_names", "fit", "noise_std"]


def noise_std(x: np.ndarray) -> float:
    """Robust white-noise std of a sampled signal: MAD of its second differences / sqrt(6),
    floored at the quantisation step / sqrt(12) (the signal's own curvature is small per sample)."""
    d2 = np.diff(x, 2)
    mad = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    steps = np.abs(np.diff(x))
    steps = steps[steps > 0]
    q = float(steps.min()) / math.sqrt(12.0) if steps.size else 0.0
    return max(mad, q, 1e-12 * max(1.0, float(np.max(np.abs(x)))))


@dataclass
class FitResult:
    """Estimates, fitted parameter set, residual statistics and the simulated windows."""

    estimates: dict[str, Estimate]
    params: PMAParams
    residual_rms: dict[str, float]
    noise: dict[str, float]
    windows: np.ndarray  # start index of each window
    simulated: np.ndarray  # (2, W + 1, n_windows): p and z of every window at the optimum
    singular_values: np.ndarray
    cost: float
    nfev: int
    seconds_simulating: float = 0.0
    plant_steps: int = 0
    info: dict[str, Any] = field(default_factory=dict)

    def fitted(self, identifiable_only: bool = True) -> dict[str, float]:
        """name -> value of the fitted parameters (by default only the identifiable ones)."""
        return {n: float(e.value) for n, e in self.estimates.items()
                if e.identifiable or not identifiable_only}


def check_names(names: list[str] | tuple[str, ...]) -> list[str]:
    """The fitted names, checked against ``FITTABLE`` (ValueError listing the valid ones)."""
    names = list(names)
    bad = [n for n in names if n not in FITTABLE]
    if bad or not names or len(set(names)) != len(names):
        raise ValueError(f"--fit {names}: each name once, from {list(FITTABLE)}")
    return names


def _stages(window: float) -> list[float]:
    """Window lengths of the continuation: short windows first (a nearly convex cost), then ``window``."""
    return [w for w in (0.03, 0.06) if w < window] + [window]


def fit(rec: Recording, names: list[str] | tuple[str, ...], nominal: PMAParams | None = None,
        initial: PMAParams | None = None, window: float = 0.1, sigma: tuple[float, float] | None = None,
        friction: str = "karnopp", backend: str = "auto", max_spread: float = 1.5,
        max_nfev: int = 60, n_boot: int = 1000, phases: bool = True) -> FitResult:
    """Fit the parameters ``names`` to a recording by multiple shooting (module docstring).

    Args:
        rec: a checked recording (``pma_gym.sysid.data``); uniform sample time.
        names: parameters to fit, from ``FITTABLE``.
        nominal: the parameter set the log-ratios refer to and the others are fixed at (Table 4.1).
        initial: start of the fit (default ``nominal``).
        window: multiple-shooting window length [s] of the last stage (shorter ones come first).
        sigma: noise std of (p [Pa], z [m]); default estimated from the data (``noise_std``).
        max_spread: a 95 % interval wider than a factor ``max_spread`` either side of the
            estimate marks the parameter as unidentifiable.
        max_nfev: at most this many function evaluations of ``least_squares``.
    """
    names = check_names(names)
    nominal = nominal or PMAParams()
    check_samples(rec, names)
    setup = FitSetup(rec, nominal, sigma or (noise_std(rec.p), noise_std(rec.z)), backend, friction, max_nfev)
    # the force threshold is fitted with the rest (breakaways move the length by tens of micrometres)
    # and rescanned on a grid; the velocity threshold only by the grid (module docstring)
    smooth = [n for n in names if n != "zdot_thr"]
    thresholds = [n for n in names if n in THRESHOLDS]
    rest = [n for n in smooth if n not in THRESHOLDS]
    state = continuation(setup, smooth, thresholds, initial or nominal, window)
    s2, jw = state.spread(rest)
    flat = profile_thresholds(setup, state, thresholds, window, max_spread, jw, s2)
    if rest and thresholds:  # the rest once more, at the thresholds' final (profile) values
        refit_rest(setup, state, rest, thresholds, window)
        s2, jw = state.spread(rest)
    boot = bootstrap(setup, state, thresholds, flat, names, window, jw, max_spread, n_boot)
    live = [n for n in thresholds if n not in flat]
    shifts, phase_sd = phase_spread(setup, state, rest, live, window, boot.logs, phases)
    estimates, evals = estimates_of(state, thresholds, flat, rest, boot, jw, s2, phase_sd, max_spread)
    return fit_result(setup, state, {n: estimates[n] for n in names}, names, window, s2, evals, boot,
                      rest, shifts, phase_sd)


def check_samples(rec: Recording, names: list[str]) -> None:
    """A uniform sample time (to 1 %) and at least two samples per fitted parameter."""
    steps_dt = np.diff(rec.t)
    uniform = np.abs(steps_dt - rec.dt) <= 0.01 * rec.dt
    if not uniform.all():
        row = int(np.flatnonzero(~uniform)[0]) + 2
        raise ValueError(f"column 't' row {row}: the sample time must be uniform (to 1 %); "
                         f"step {float(steps_dt[row - 2])!r} s against the median {rec.dt!r} s")
    if len(rec.t) < 2 * len(names):
        raise ValueError(f"{len(rec.t)} samples are too few for {len(names)} parameters")


@dataclass
class FitState:
    """Where the fit stands between its phases: the estimate, the start states of its windows,
    the last problem solved and its solution (None while only thresholds were scanned), and the
    windows kept (``Problem.flag_outliers``; None: all)."""

    current: PMAParams
    states: np.ndarray | None = None
    prob: Problem | None = None
    sol: Any = None
    keep: np.ndarray | None = None

    def settle(self, prob: Problem, sol: Any) -> None:
        """Take ``prob`` solved by ``sol`` as the last fit, and its start states at the solution."""
        self.prob, self.sol = prob, sol
        self.states = prob.start_states(sol.x)

    def spread(self, rest: list[str]) -> tuple[float, np.ndarray | None]:
        """Residual variance at the last solution (1 without one) and the reduced Jacobian per window
        of ``rest`` (None without them)."""
        if self.prob is None:
            return 1.0, None
        s2 = self.prob.residual_variance(self.sol.x)
        if not rest:
            return s2, None
        return s2, self.prob.jac_windows(self.sol.x)[:, :, [self.prob.names.index(n) for n in rest]]


def continuation(setup: FitSetup, smooth: list[str], thresholds: list[str], start: PMAParams,
                 window: float) -> FitState:
    """The stages of windows (``_stages``): in each, the thresholds moved to the best of a grid
    (their cost is a staircase: a gradient step stalls on a stair), then the smooth parameters
    fitted; at the last stage the outlier windows are left out first."""
    state = FitState(start)
    coarse = np.exp(np.linspace(math.log(0.5), math.log(2.0), 25))
    for w in _stages(window):
        for name in thresholds:
            grid = coarse if w == _stages(window)[0] else coarse ** 0.25
            cost, state.states = setup.threshold_scan(name, state.current, grid, w, state.states)
            factor = grid[int(np.argmin(cost))]
            state.current = scaled(state.current, name, factor)
        if smooth:
            fixed = {n: float(getattr(state.current, n)) for n in thresholds if n not in smooth}
            prob = setup.problem(smooth, setup.nominal.with_changes(**fixed), w)
            prob.inner_iters = 8 if w == window else 4  # last stage: converged start states, smooth cost
            prob.start_from(state.states)
            theta = prob.theta_of(state.current)
            if w == window:
                state.keep = prob.flag_outliers(theta)
            state.settle(prob, setup.solve(prob, theta))
            state.current = prob.params_of(state.sol.x)
    return state


def profile_thresholds(setup: FitSetup, state: FitState, thresholds: list[str], window: float,
                       max_spread: float, jw: np.ndarray | None, s2: float) -> set[str]:
    """Each threshold moved to the best point of its linearised profile (start states refitted, the
    rest moved by a Gauss-Newton step) on a coarse grid (x1/max_spread ... x max_spread), then a fine
    one (+-8 %) about its best. Returns the thresholds whose profile is flat over the whole coarse
    grid (never exercised)."""
    flat = set()
    wide = np.exp(np.linspace(-math.log(max_spread), math.log(max_spread), 41))
    for name in thresholds:
        for coarse_pass, grid in ((True, wide), (False, np.exp(np.linspace(-0.08, 0.08, 33)))):
            r, a_all = setup.profile_windows(name, state.current, grid, window, state.states, keep=state.keep)
            cost = profile_cost(r, jw)
            best = int(np.argmin(cost))
            state.states = a_all[best]
            state.current = scaled(state.current, name, grid[best])
            if coarse_pass and cost[0] <= cost[best] + 3.84 * s2 and cost[-1] <= cost[best] + 3.84 * s2:
                flat.add(name)  # flat over the whole coarse grid: never exercised
                break
    return flat


def refit_rest(setup: FitSetup, state: FitState, rest: list[str], thresholds: list[str],
               window: float) -> None:
    """The smooth parameters ``rest`` refitted at the thresholds' values of ``state``."""
    fixed = {n: float(getattr(state.current, n)) for n in thresholds}
    final = setup.problem(rest, setup.nominal.with_changes(**fixed), window, keep=state.keep)
    final.inner_iters = 8
    final.start_from(state.states)
    final.count_from(state.prob)
    nfev = state.sol.nfev
    sol = setup.solve(final, final.theta_of(state.current))
    sol.nfev += nfev
    state.settle(final, sol)
    state.current = final.params_of(sol.x).with_changes(**fixed)


@dataclass
class Bootstrap:
    """The window bootstrap of a fit: the thresholds' grid ``logs`` (log-ratios about the estimate),
    each threshold's picked grid indices (row 0 the data's) and linearised profile, and the others'
    steps (B, n)."""

    logs: np.ndarray
    picks: dict[str, np.ndarray]
    costs: dict[str, np.ndarray]
    delta: np.ndarray

    @property
    def replicates(self) -> int:
        return len(self.delta) - 1


def bootstrap(setup: FitSetup, state: FitState, thresholds: list[str], flat: set[str], names: list[str],
              window: float, jw: np.ndarray | None, max_spread: float, n_boot: int) -> Bootstrap:
    """The bootstrap over windows of the linearised fit (``intervals.window_bootstrap``) at ``state``:
    the profiles of the thresholds that were exercised, and ``n_boot`` replicates (seeded)."""
    prob = state.prob
    nw = prob.nw if prob is not None else setup.problem(names, setup.nominal, window).nw
    if jw is not None:
        hw = hessians(jw, nw)
        g0 = np.einsum("wmn,wm->wn", jw, prob.residual_windows(state.sol.x))
    else:
        hw, g0 = np.zeros((nw, 0, 0)), np.zeros((nw, 0))
    logs = np.concatenate([np.linspace(-math.log(max_spread), -0.1, 9), np.linspace(-0.08, 0.08, 17),
                           np.linspace(0.1, math.log(max_spread), 9)])
    centre = 16
    profiles = {}
    for name in thresholds:
        if name not in flat:
            r, _ = setup.profile_windows(name, state.current, np.exp(logs), window, state.states,
                                         keep=state.keep)
            profiles[name] = reduce_windows(r, jw)
    rng = np.random.default_rng(0)
    weights = np.vstack([np.ones(nw), rng.multinomial(nw, np.full(nw, 1.0 / nw), size=n_boot)]).astype(float)
    return Bootstrap(logs, *window_bootstrap(profiles, centre, hw, g0, weights))


def phase_spread(setup: FitSetup, state: FitState, rest: list[str], live: list[str], window: float,
                 logs: np.ndarray, phases: bool) -> tuple[list[dict[str, float]], dict[str, float]]:
    """The window-phase term: the fit repeated on windows shifted by a third and two thirds of a
    window (``phase_refit``; none unless ``phases``), and the rms of the changes per parameter."""
    w = state.prob.w if state.prob is not None else 0
    shifts = [phase_refit(setup, rest, live, state.current, window, int(round(k * w / 3)), logs)
              for k in (1, 2)] if phases else []
    phase_sd = {n: math.sqrt(float(np.mean([d[n] ** 2 for d in shifts]))) if shifts else 0.0
                for n in rest + live}
    return shifts, phase_sd


def estimates_of(state: FitState, thresholds: list[str], flat: set[str], rest: list[str], boot: Bootstrap,
                 jw: np.ndarray | None, s2: float, phase_sd: dict[str, float],
                 max_spread: float) -> tuple[dict[str, Estimate], np.ndarray]:
    """Every fitted parameter's estimate and interval (``intervals``), and the eigenvalues of the
    reduced Gauss-Newton matrix of ``rest`` (none without them)."""
    current = state.current
    estimates = {name: unexercised(name, float(getattr(current, name)), max_spread) if name in flat else
                 threshold_estimate(name, float(getattr(current, name)), boot.costs[name],
                                    boot.logs[boot.picks[name][1:]], boot.logs, s2, max_spread)
                 for name in thresholds}
    if jw is None:
        return estimates, np.zeros(0)
    prob = state.prob
    one_sided = {n: bool(prob.one_sided[prob.names.index(n)]) for n in rest}
    smooth, evals = smooth_estimates(rest, current, jw, s2, boot.delta, phase_sd, one_sided, max_spread)
    return {**estimates, **smooth}, evals


def fit_result(setup: FitSetup, state: FitState, estimates: dict[str, Estimate], names: list[str],
               window: float, s2: float, evals: np.ndarray, boot: Bootstrap, rest: list[str],
               shifts: list[dict[str, float]], phase_sd: dict[str, float]) -> FitResult:
    """The ``FitResult``: the windows simulated once more at the estimate, and what the fit found on
    its way (``info``)."""
    prob = state.prob or setup.problem(names, setup.nominal, window)
    states = state.states
    a_opt = states if states is not None and states.size == 3 * prob.nw else np.zeros(3 * prob.nw)
    sol = state.sol
    sim = prob.simulate([state.current], [prob.states(a_opt)])
    res = np.stack([sim[0] - prob.p_meas, sim[1] - prob.z_meas])
    res_scaled = prob.residuals(sim)
    delta = boot.delta
    return FitResult(
        estimates=estimates, params=state.current,
        residual_rms={"p": float(np.sqrt(np.mean(res[0] ** 2))), "z": float(np.sqrt(np.mean(res[1] ** 2)))},
        noise={"p": setup.sigma[0], "z": setup.sigma[1]}, windows=prob.starts, simulated=sim,
        singular_values=np.sqrt(np.clip(evals[::-1], 0, None)), cost=float(np.sum(res_scaled ** 2) / 2),
        nfev=int(sol.nfev) if sol is not None else 0,
        seconds_simulating=prob.sim_seconds, plant_steps=prob.plant_steps,
        info={"window_samples": prob.w, "residual_variance": s2, "states": a_opt,
              "bootstrap_replicates": boot.replicates,
              "bootstrap_step": dict(zip(rest, map(float, delta[0]), strict=True)),
              "profiles": {n: (boot.logs, boot.costs[n], boot.logs[boot.picks[n]]) for n in boot.costs},
              "phase_shifts": shifts, "phase_sd": phase_sd,
              "outlier_windows": [] if state.keep is None else [int(i) for i in np.flatnonzero(~state.keep)],
              "boot_sd": dict(zip(rest, map(float, np.std(delta[1:], axis=0)), strict=True)),
              "status": sol.message if sol is not None else "thresholds only"},
    )


def phase_refit(setup: FitSetup, rest: list[str], thresholds: list[str], current: PMAParams, window: float,
                offset: int, logs: np.ndarray) -> dict[str, float]:
    """The fit once more on windows shifted by ``offset`` samples, from the estimate ``current``:
    each threshold of ``thresholds`` at the best point of its linearised profile on the grid
    ``current`` x exp(``logs``), then ``rest`` refitted. Returns name -> log(new / estimate).

    The same data on other window boundaries: what changes is which stick decisions fall inside
    a window (the staircase of the cost), not the noise; the spread of these refits measures the
    part of the estimator's error the noise model does not.
    """
    fixed = {n: float(getattr(current, n)) for n in thresholds}
    out: dict[str, float] = {}
    jw = sol_x = states = keep = None
    if rest:
        prob = setup.problem(rest, setup.nominal.with_changes(**fixed), window, offset)
        sol_x = prob.theta_of(current)
        prob.a_best = prob.state_steps(current, np.zeros(3 * prob.nw), 12)[0]
        keep = prob.flag_outliers(sol_x)
        prob.inner_iters = 8
        jw = prob.jac_windows(sol_x)
        states = prob.start_states(sol_x)
    for name in thresholds:
        r, a_all = setup.profile_windows(name, current, np.exp(logs), window, states, offset, keep)
        best = int(np.argmin(profile_cost(r, jw)))
        out[name] = float(logs[best])
        fixed[name] = float(getattr(current, name) * math.exp(logs[best]))
        states = a_all[best]
    if rest:
        refit = setup.problem(rest, setup.nominal.with_changes(**fixed), window, offset, keep)
        refit.inner_iters = 8
        refit.start_from(states)
        sol = setup.solve(refit, sol_x)
        out.update({n: float(sol.x[j] - sol_x[j]) for j, n in enumerate(rest)})
    return out
