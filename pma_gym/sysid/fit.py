"""Fitting plant parameters to a recording: multiple shooting with a batched Jacobian.

Method (why multiple shooting, not smoothing):

* The thesis plant is open-loop unstable (SPEC 1.6), and the Karnopp law makes a trajectory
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
  exceeds 10 times the median window's is left out (``_Problem.flag_outliers``): a start-state
  fit caught in a wrong branch of the unstable, switching plant, which would otherwise weigh as
  much as hundreds of good windows.
* The Karnopp thresholds act through discrete stick decisions, so the cost is a staircase in
  them: before every stage each is moved to the best of a grid; after the smooth fit its value
  is the best point of its linearised profile (``_linearised_profile``: start states refitted at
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
   every window projected out) and a bootstrap over windows (``_window_bootstrap``): windows
   drawn with replacement, each replicate's thresholds the best points of its linearised
   profile and the others moved by the Gauss-Newton step of its weighted gradient at those
   thresholds. For the smooth parameters this is the cluster-robust (sandwich) covariance over
   windows, (J^T J)^-1 (sum_w J_w^T r_w r_w^T J_w) (J^T J)^-1, with the thresholds' own
   uncertainty carried into the others through the replicates;
2. window phase, for the smooth parameters: the fit repeated on windows shifted by a third and
   two thirds of a window (``_phase_refit``: thresholds re-picked there, the others refitted),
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
import scipy.optimize

from pma_gym.params import PMAParams
from pma_gym.sysid.data import Recording
from pma_gym.sysid.simulate import param_table, simulate_windows

FITTABLE = ("c", "chi", "K", "C", "F_thr", "zdot_thr", "ms", "h", "f")
THRESHOLDS = ("F_thr", "zdot_thr")
Z95 = 1.959963984540054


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
class Estimate:
    """One fitted parameter: value, approximate 95 % interval, and whether the data identify it."""

    name: str
    value: float
    low: float
    high: float
    identifiable: bool
    note: str = ""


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


def _local_fit(x: np.ndarray, starts: np.ndarray, dt: float, k: int,
               degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope at each start of a polynomial fitted to the ``k`` samples from there on."""
    tau = np.arange(k) * dt
    basis = np.vander(tau, degree + 1, increasing=True)
    seg = x[np.minimum(starts[:, None] + np.arange(k), len(x) - 1)]
    coef = np.linalg.lstsq(basis, seg.T, rcond=None)[0]
    return coef[0], (coef[1] if degree >= 1 else np.zeros_like(coef[0]))


def _solve_psd(h: np.ndarray, b: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """x = H^+ b for stacks of symmetric positive semi-definite H (..., n, n) and b (..., n).

    A direction of H below ``rtol`` times its largest eigenvalue is one the data do not move
    (a load that barely moves leaves the Gauss-Newton matrix singular): the pseudo-inverse gives
    it no step instead of the LinAlgError (or the huge step) of ``np.linalg.solve``.
    """
    evals, evecs = np.linalg.eigh(h)
    tol = rtol * np.maximum(np.max(np.abs(evals), axis=-1, keepdims=True), 1e-300)
    inv = np.where(evals > tol, 1.0 / np.where(evals > tol, evals, 1.0), 0.0)
    coef = np.einsum("...nk,...n->...k", evecs, b) * inv
    return np.einsum("...nk,...k->...n", evecs, coef)


class _Problem:
    """Residuals and the batched Jacobian of the multiple-shooting fit of one recording."""

    def __init__(self, rec: Recording, names: list[str], nominal: PMAParams, window: float,
                 sigma: tuple[float, float], backend: str, friction: str, offset: int = 0,
                 keep: np.ndarray | None = None) -> None:
        dt = rec.dt
        self.rec, self.names, self.nominal = rec, names, nominal
        self.backend, self.friction = backend, friction
        self.dt = dt
        self.w = max(2, int(round(window / dt)))
        n = len(rec.t)
        self.starts = np.arange(offset, n - self.w, self.w)
        if len(self.starts) == 0:
            raise ValueError(f"the recording ({n} samples) is shorter than one window of {self.w} samples")
        self.nw = len(self.starts)
        self.keep = np.ones(self.nw, dtype=bool) if keep is None else np.asarray(keep, dtype=bool)
        idx = self.starts[None, :] + np.arange(self.w + 1)[:, None]  # (W+1, nw)
        self.p_meas, self.z_meas = rec.p[idx], rec.z[idx]
        self.u = rec.u[idx[:-1]]
        self.sigma = sigma
        self.sv = 1e-4  # m/s: scale of the start velocity unknowns
        k = min(15, self.w)
        self.p_guess = _local_fit(rec.p, self.starts, dt, k, 2)[0]
        z0, v = _local_fit(rec.z, self.starts, dt, k, 2)
        # at rest or moving: the slope of a line through the first 40 ms (std v_noise if at rest)
        kf = min(40, self.w)
        slope = _local_fit(rec.z, self.starts, dt, kf, 1)[1]
        v_noise = sigma[1] * math.sqrt(12.0) / (dt * kf ** 1.5)
        self.v_free = np.abs(slope) > 3 * v_noise
        self.z_guess = np.where(self.v_free, z0, _local_fit(rec.z, self.starts, dt, k, 0)[0])
        self.v_guess = np.where(self.v_free, v, 0.0)
        self.nom = np.array([float(getattr(nominal, k)) for k in names])
        self.h = np.array([0.05 if k in THRESHOLDS else 0.01 for k in names])
        self.h_state = 1.0
        self.n = len(names)
        self.sim_seconds, self.plant_steps = 0.0, 0
        self.one_sided = np.zeros(self.n, dtype=bool)  # set by jac_windows
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.a_best, self.best_cost, self.inner_iters = np.zeros(3 * self.nw), math.inf, 4

    def params_of(self, theta: np.ndarray) -> PMAParams:
        return self.nominal.with_changes(**dict(zip(self.names, map(float, self.nom * np.exp(theta)),
                                                    strict=True)))

    def _states(self, a: np.ndarray) -> np.ndarray:
        a = a.reshape(self.nw, 3)
        return np.array([self.p_guess + self.sigma[0] * a[:, 0], self.z_guess + self.sigma[1] * a[:, 1],
                         self.v_guess + self.sv * a[:, 2]])

    def _residuals(self, sim: np.ndarray) -> np.ndarray:
        """(2, W+1, k*nw) scaled residuals of k batched sets; a diverged plant gives large finite ones."""
        k = sim.shape[2] // self.nw
        pm, zm = np.tile(self.p_meas, (1, k)), np.tile(self.z_meas, (1, k))
        with np.errstate(invalid="ignore", over="ignore"):
            r = np.stack([(sim[0] - pm) / self.sigma[0], (sim[1] - zm) / self.sigma[1]])
        r = np.clip(np.nan_to_num(r, nan=1e4, posinf=1e4, neginf=-1e4), -1e4, 1e4)
        return r * np.tile(self.keep, k)  # an outlier window (flag_outliers) counts for nothing

    def flag_outliers(self, theta: np.ndarray, factor: float = 10.0) -> np.ndarray:
        """Leave out the windows the model cannot follow at ``theta``: those whose cost, start
        state fitted, exceeds ``factor`` times the median window's (a start-state fit stuck in
        a wrong branch of the unstable, switching plant; one such window weighs as much as
        hundreds of good ones). Sets and returns ``keep``."""
        self.keep = np.ones(self.nw, dtype=bool)
        self._cache = {}
        a, r = self._state_steps(self.params_of(theta), self.a_best, 12)
        cost = np.sum(r * r, axis=(0, 1))
        self.keep = cost <= factor * float(np.median(cost))
        self.a_best, self.best_cost, self._cache = a, math.inf, {}
        return self.keep

    @property
    def dof(self) -> int:
        """Residual degrees of freedom: the kept windows' samples less their start states and the
        parameters."""
        m = int(self.keep.sum())
        return max(2 * (self.w + 1) * m - 3 * m - self.n, 1)

    def simulate(self, param_sets: list[PMAParams], x0s: list[np.ndarray]) -> np.ndarray:
        """One batch: set j on every window from start states x0s[j]; (2, W+1, nw * len(sets))."""
        import time

        table = np.repeat(param_table(param_sets), self.nw, axis=1)
        x0 = np.concatenate(x0s, axis=1)
        u = np.tile(self.u, (1, len(param_sets)))
        t0 = time.perf_counter()
        sim = simulate_windows(self.rec.plant, table, x0, u, self.dt, friction=self.friction,
                               backend=self.backend)
        self.sim_seconds += time.perf_counter() - t0
        self.plant_steps += u.size
        return sim

    def _state_steps(self, par: PMAParams, a: np.ndarray, iters: int) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Newton on every window's start state at fixed parameters (batched, damped).

        Returns the best start states found and the residuals (2, W+1, nw) there.
        """
        best_a, best_r = self.state_steps_many([par], a[None], iters)
        return best_a[0], best_r[:, :, 0]

    def state_steps_many(self, pars: list[PMAParams], a: np.ndarray,
                         iters: int) -> tuple[np.ndarray, np.ndarray]:
        """``_state_steps`` for K parameter sets at once: a (K, 3*nw) -> best (K, 3*nw), (2, W+1, K, nw).

        Each iteration is one batch of 7 K sets (each set's start states and their 6 perturbations).
        """
        n_sets, nw = len(pars), self.nw
        cur = np.array(a, dtype=float).reshape(n_sets, nw, 3)
        best_a, best_r, best_c = cur.copy(), None, None
        lam = np.full((n_sets, nw), 1e-3)
        mask = np.stack([np.ones(nw), np.ones(nw), self.v_free.astype(float)], axis=1)  # (nw, 3)
        for _ in range(iters):
            sets, states = [], []
            for j in range(n_sets):
                sets += [pars[j]] * 7
                states.append(self._states(cur[j].ravel()))
                for k in range(3):
                    for sgn in (1.0, -1.0):
                        aa = cur[j].copy()
                        aa[:, k] += sgn * self.h_state * mask[:, k]
                        states.append(self._states(aa.ravel()))
            r = self._residuals(self.simulate(sets, states)).reshape(2, self.w + 1, n_sets, 7, nw)
            r0 = r[:, :, :, 0]  # (2, W+1, K, nw)
            c = np.sum(r0 * r0, axis=(0, 1))  # (K, nw)
            if best_r is None:
                best_r, best_c = r0.copy(), c
            else:
                better = c < best_c
                best_a[better] = cur[better]
                best_r[:, :, better] = r0[:, :, better]
                best_c = np.where(better, c, best_c)
                lam = np.where(better, lam * 0.3, lam * 10.0)
            jn = (r[:, :, :, 1::2] - r[:, :, :, 2::2]) / (2 * self.h_state)  # (2, W+1, K, 3, nw)
            jn = jn.transpose(2, 4, 0, 1, 3).reshape(n_sets, nw, -1, 3)
            rr = best_r.transpose(2, 3, 0, 1).reshape(n_sets, nw, -1)
            jtj = np.einsum("swik,swil->swkl", jn, jn)
            jtr = np.einsum("swik,swi->swk", jn, rr)
            scale = np.trace(jtj, axis1=2, axis2=3)[..., None, None] / 3 + 1e-12
            step = -np.linalg.solve(jtj + lam[..., None, None] * scale * np.eye(3), jtr[..., None])[..., 0]
            cur = best_a + step * mask
        return best_a.reshape(n_sets, -1), best_r

    def fun(self, theta: np.ndarray) -> np.ndarray:
        """Residuals at ``theta`` with every window's start state fitted (variable projection)."""
        key = theta.tobytes()
        if key not in self._cache:
            a, r = self._state_steps(self.params_of(theta), self.a_best, self.inner_iters)
            cost = float(np.sum(r * r))
            if cost < self.best_cost:  # warm start the next evaluation from the best point so far
                self.best_cost, self.a_best = cost, a
            self._cache = {key: (a, r.ravel())}
        return self._cache[key][1]

    def jac_windows(self, theta: np.ndarray) -> np.ndarray:
        """The reduced Jacobian per window, (nw, 2 (W+1), n), from ONE batched simulation of the
        1 + 2*(n_params + 3) sets.

        Columns: d residual / d theta_j (central differences), with each window's start-state
        directions projected out (Kaufman's variable-projection Jacobian). Row order within a
        window: p then z, each over the window's W+1 samples.
        """
        self.fun(theta)
        a = self._cache[theta.tobytes()][0]
        base = self._states(a)
        sets, states = [], []
        for j in range(self.n):
            for s in (1.0, -1.0):
                th = theta.copy()
                th[j] += s * self.h[j]
                sets.append(self.params_of(th))
                states.append(base)
        par = self.params_of(theta)
        for k in range(3):
            for s in (1.0, -1.0):
                aa = a.reshape(self.nw, 3).copy()
                aa[:, k] += s * self.h_state * (self.v_free if k == 2 else 1.0)
                sets.append(par)
                states.append(self._states(aa))
        sets.append(par)
        states.append(base)
        sim = self.simulate(sets, states)
        r = self._residuals(sim).reshape(2, self.w + 1, len(sets), self.nw)
        d = (r[:, :, 0:-1:2] - r[:, :, 1:-1:2])  # (2, W+1, n+3, nw): up minus down
        up, down = (np.sqrt(np.sum(x * x, axis=(0, 1, 3))) for x in
                    (r[:, :, 0:2 * self.n:2] - r[:, :, -1:], r[:, :, -1:] - r[:, :, 1:2 * self.n:2]))
        # a parameter that moves the residuals one way only sits on a kink of the cost (e.g. where
        # the stuck load of a recording that barely moves would start to slip): bounded, not measured
        self.one_sided = np.minimum(up, down) < 0.1 * np.maximum(up, down)
        jt = d[:, :, :self.n] / (2 * self.h[None, None, :, None])
        jn = d[:, :, self.n:] / (2 * self.h_state)
        jt = jt.transpose(3, 0, 1, 2).reshape(self.nw, -1, self.n)  # per window
        jn = jn.transpose(3, 0, 1, 2).reshape(self.nw, -1, 3)
        u, s, _ = np.linalg.svd(jn, full_matrices=False)
        keep = s > 1e-9 * np.maximum(s.max(axis=1, keepdims=True), 1e-300)
        q = u * keep[:, None, :]
        return jt - q @ (q.transpose(0, 2, 1) @ jt)

    def jac(self, theta: np.ndarray) -> np.ndarray:
        """``jac_windows`` in the residual order (2, W+1, nw) of ``fun``: (2 (W+1) nw, n)."""
        jt = self.jac_windows(theta)
        return jt.reshape(self.nw, 2, self.w + 1, self.n).transpose(1, 2, 0, 3).reshape(-1, self.n)

    def residual_windows(self, theta: np.ndarray) -> np.ndarray:
        """The residuals of ``fun`` per window, (nw, 2 (W+1)), in ``jac_windows``' row order."""
        return self.fun(theta).reshape(2, self.w + 1, self.nw).transpose(2, 0, 1).reshape(self.nw, -1)


def _threshold_scan(rec: Recording, name: str, base: PMAParams, factors: np.ndarray, window: float,
                    sigma: tuple[float, float], backend: str, friction: str,
                    states: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """A quick scan of the cost in threshold ``name``: ``base`` with it times each factor (one batch).

    The start states are fitted at ``base`` and then held (biased towards ``base``; the stages'
    rescans). Returns the costs and those start states.
    """
    prob = _Problem(rec, [name], base, window, sigma, backend, friction)
    prob.a_best = states if states is not None and states.size == 3 * prob.nw else np.zeros(3 * prob.nw)
    sets = [base.with_changes(**{name: float(getattr(base, name)) * f}) for f in factors]
    prob.fun(np.zeros(1))
    a = prob._cache[np.zeros(1).tobytes()][0]
    r = prob._residuals(prob.simulate(sets, [prob._states(a)] * len(sets)))
    return np.sum(r.reshape(2, prob.w + 1, len(sets), prob.nw) ** 2, axis=(0, 1, 3)), a


def _profile_windows(rec: Recording, name: str, base: PMAParams, factors: np.ndarray, window: float,
                     sigma: tuple[float, float], backend: str, friction: str,
                     states: np.ndarray | None, offset: int = 0,
                     keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Profile of threshold ``name`` per window: ``base`` with it times each factor, the start
    states refitted for every factor (all factors in the same batches).

    Returns the residuals (K, nw, 2 (W+1)) and the start states of each factor (K, 3 nw).
    """
    prob = _Problem(rec, [name], base, window, sigma, backend, friction, offset, keep)
    a0 = states if states is not None and states.size == 3 * prob.nw else np.zeros(3 * prob.nw)
    sets = [base.with_changes(**{name: float(getattr(base, name)) * f}) for f in factors]
    best_a, best_r = prob.state_steps_many(sets, np.tile(a0, (len(sets), 1)), 3)
    return best_r.transpose(2, 3, 0, 1).reshape(len(sets), prob.nw, -1), best_a


def _reduce(r: np.ndarray, jw: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Per-window costs (K, nw) and gradients J_w^T r (K, nw, n) of profile residuals r (K, nw, M),
    J_w (nw, M, n) the other parameters' reduced Jacobian of each window (None: no others)."""
    c = np.sum(r * r, axis=2)
    if jw is None:
        return c, np.zeros(c.shape + (0,))
    return c, np.einsum("wmn,kwm->kwn", jw, r)


def _hessians(jw: np.ndarray | None, nw: int) -> np.ndarray:
    """Gauss-Newton matrices J_w^T J_w of each window, (nw, n, n)."""
    return np.zeros((nw, 0, 0)) if jw is None else np.einsum("wmn,wmk->wnk", jw, jw)


def _linearised_profile(c: np.ndarray, g: np.ndarray, hw: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Cost of each grid point with the windows weighted (B, nw) and the other parameters moved by
    one Gauss-Newton step: sum_w m_w c_w - G^T H^-1 G, G = sum_w m_w g_w, H = sum_w m_w H_w. (B, K)."""
    cb = weights @ c.T
    if g.shape[2] == 0:
        return cb
    gb = np.einsum("bw,kwn->bkn", weights, g)
    h = np.einsum("bw,wnl->bnl", weights, hw)
    return cb - np.einsum("bkn,bkn->bk", gb, _solve_psd(h[:, None], gb))


def _profile_cost(r: np.ndarray, jw: np.ndarray | None) -> np.ndarray:
    """The data's linearised profile (every window weighted 1) of residuals r (K, nw, M)."""
    return _linearised_profile(*_reduce(r, jw), _hessians(jw, r.shape[1]), np.ones((1, r.shape[1])))[0]


def _window_bootstrap(profiles: dict[str, tuple[np.ndarray, np.ndarray]], centre: int, hw: np.ndarray,
                      g0: np.ndarray, weights: np.ndarray) -> tuple[dict, dict, np.ndarray]:
    """Bootstrap over windows of the linearised fit.

    Each replicate b weights the windows by ``weights[b]`` (multinomial counts; row 0 all ones is
    the data themselves). Per threshold it takes the grid point of least linearised profile cost;
    the other parameters move by the Gauss-Newton step -H_b^-1 G_b of their weighted gradient at
    the thresholds picked (threshold effects added: G_b = G_b(estimate) + sum_T [G_b(T picked) -
    G_b(T at the estimate, grid index ``centre``)]). Returns the picked grid indices and the data's
    linearised profile of each threshold, and the steps (B, n) of the others in log-ratio.
    """
    total = weights @ g0
    h = np.einsum("bw,wnl->bnl", weights, hw)
    picks, costs = {}, {}
    rows = np.arange(weights.shape[0])
    for name, (c, g) in profiles.items():
        prof = _linearised_profile(c, g, hw, weights)
        pick = np.argmin(prof, axis=1)
        picks[name], costs[name] = pick, prof[0]
        if g.shape[2]:
            gb = np.einsum("bw,kwn->bkn", weights, g)
            total = total + gb[rows, pick] - gb[:, centre]
    delta = -_solve_psd(h, total) if g0.shape[1] else np.zeros((len(rows), 0))
    return picks, costs, delta


def _phase_refit(rec: Recording, rest: list[str], thresholds: list[str], current: PMAParams,
                 nominal: PMAParams, window: float, sigma: tuple[float, float], backend: str, friction: str,
                 offset: int, logs: np.ndarray, max_nfev: int) -> dict[str, float]:
    """The fit once more on windows shifted by ``offset`` samples, from the estimate ``current``:
    each threshold of ``thresholds`` at the best point of its linearised profile on the grid
    ``current`` x exp(``logs``), then ``rest`` refitted. Returns name -> log(new / estimate).

    The same data on other window boundaries: what changes is which stick decisions fall inside
    a window (the staircase of the cost), not the noise; the spread of these refits measures the
    part of the estimator's error the noise model does not.
    """
    fixed = {n: float(getattr(current, n)) for n in thresholds}
    out: dict[str, float] = {}
    jw = sol_x = prob = None
    if rest:
        prob = _Problem(rec, rest, nominal.with_changes(**fixed), window, sigma, backend, friction, offset)
        sol_x = np.log(np.array([float(getattr(current, k)) for k in rest]) / prob.nom)
        prob.a_best = prob._state_steps(current, np.zeros(3 * prob.nw), 12)[0]
        keep = prob.flag_outliers(sol_x)
        prob.inner_iters = 8
        jw = prob.jac_windows(sol_x)
    else:
        keep = None
    states = prob._cache[sol_x.tobytes()][0] if prob is not None else None
    for name in thresholds:
        r, a_all = _profile_windows(rec, name, current, np.exp(logs), window, sigma, backend, friction,
                                    states, offset, keep)
        best = int(np.argmin(_profile_cost(r, jw)))
        out[name] = float(logs[best])
        fixed[name] = float(getattr(current, name) * math.exp(logs[best]))
        states = a_all[best]
    if rest:
        refit = _Problem(rec, rest, nominal.with_changes(**fixed), window, sigma, backend, friction, offset,
                         keep)
        refit.inner_iters, refit.a_best = 8, states
        sol = scipy.optimize.least_squares(refit.fun, sol_x, jac=refit.jac,
                                           bounds=_log_bounds(rest, rec, nominal),
                                           method="trf", x_scale=1.0, max_nfev=max_nfev, xtol=1e-8,
                                           ftol=1e-10)
        out.update({n: float(sol.x[j] - sol_x[j]) for j, n in enumerate(rest)})
    return out


def _log_bounds(names: list[str], rec: Recording, nominal: PMAParams) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the fitted log-ratios: a factor 20 either way, and h no shorter than keeps the
    recorded lengths and z_min inside the force law's range (h/sqrt(3) above them; PMAParams
    refuses a set without): a recording that barely moves must not walk the fit out of it."""
    lo, hi = np.full(len(names), -math.log(20.0)), np.full(len(names), math.log(20.0))
    if "h" in names:
        shortest = 1.001 * math.sqrt(3.0) * max(float(nominal.z_min), float(np.max(rec.z)))
        lo[names.index("h")] = max(lo[names.index("h")], math.log(shortest / float(nominal.h)))
    return lo, hi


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
    steps_dt = np.diff(rec.t)
    uniform = np.abs(steps_dt - rec.dt) <= 0.01 * rec.dt
    if not uniform.all():
        row = int(np.flatnonzero(~uniform)[0]) + 2
        raise ValueError(f"column 't' row {row}: the sample time must be uniform (to 1 %); "
                         f"step {float(steps_dt[row - 2])!r} s against the median {rec.dt!r} s")
    if len(rec.t) < 2 * len(names):
        raise ValueError(f"{len(rec.t)} samples are too few for {len(names)} parameters")
    sigma = sigma or (noise_std(rec.p), noise_std(rec.z))
    start = initial or nominal
    # the force threshold is fitted with the rest (breakaways move the length by tens of micrometres)
    # and rescanned on a grid; the velocity threshold only by the grid (module docstring)
    smooth = [n for n in names if n != "zdot_thr"]
    keep = None  # windows left out as outliers (flag_outliers), fixed at the start of the last stage
    thresholds = [n for n in names if n in THRESHOLDS]
    current, states = start, None
    coarse = np.exp(np.linspace(math.log(0.5), math.log(2.0), 25))
    prob = sol = None
    for w in _stages(window):
        # thresholds: the best of a grid (their cost is a staircase: a gradient step stalls on a stair)
        for name in thresholds:
            grid = coarse if w == _stages(window)[0] else coarse ** 0.25
            cost, states = _threshold_scan(rec, name, current, grid, w, sigma, backend, friction, states)
            factor = grid[int(np.argmin(cost))]
            current = current.with_changes(**{name: float(getattr(current, name)) * factor})
        if smooth:
            fixed = {n: float(getattr(current, n)) for n in thresholds if n not in smooth}
            prob = _Problem(rec, smooth, nominal.with_changes(**fixed), w, sigma, backend, friction)
            prob.inner_iters = 8 if w == window else 4  # last stage: converged start states, smooth cost
            if states is not None and states.size == 3 * prob.nw:
                prob.a_best = states
            theta = np.log(np.array([float(getattr(current, k)) for k in smooth]) / prob.nom)
            if w == window:
                keep = prob.flag_outliers(theta)
            sol = scipy.optimize.least_squares(prob.fun, theta, jac=prob.jac,
                                               bounds=_log_bounds(smooth, rec, nominal),
                                               method="trf", x_scale=1.0, max_nfev=max_nfev, xtol=1e-8,
                                               ftol=1e-10)
            prob.fun(sol.x)
            current = prob.params_of(sol.x)
            states = prob._cache[sol.x.tobytes()][0]
    estimates: dict[str, Estimate] = {}

    def residual_variance() -> float:
        if not smooth:
            return 1.0
        r = prob._cache[sol.x.tobytes()][1]
        return float(r @ r) / prob.dof

    rest = [n for n in smooth if n not in THRESHOLDS]

    def rest_jacobian() -> np.ndarray | None:  # the reduced Jacobian of the rest, per window
        if not rest:
            return None
        return prob.jac_windows(sol.x)[:, :, [prob.names.index(n) for n in rest]]

    s2 = residual_variance()
    jw = rest_jacobian()
    # threshold values: the linearised profile (states refitted, the rest moved by a Gauss-Newton
    # step) on a coarse grid (x1/max_spread ... x max_spread), then a fine one (+-8 %) about its best
    flat = set()
    wide = np.exp(np.linspace(-math.log(max_spread), math.log(max_spread), 41))
    for name in thresholds:
        for coarse_pass, grid in ((True, wide), (False, np.exp(np.linspace(-0.08, 0.08, 33)))):
            r, a_all = _profile_windows(rec, name, current, grid, window, sigma, backend, friction, states,
                                        keep=keep)
            cost = _profile_cost(r, jw)
            best = int(np.argmin(cost))
            states = a_all[best]
            current = current.with_changes(**{name: float(getattr(current, name) * grid[best])})
            if coarse_pass and cost[0] <= cost[best] + 3.84 * s2 and cost[-1] <= cost[best] + 3.84 * s2:
                flat.add(name)  # flat over the whole coarse grid: never exercised
                break
    if rest and thresholds:  # the rest once more, at the thresholds' final (profile) values
        fixed = {n: float(getattr(current, n)) for n in thresholds}
        final = _Problem(rec, rest, nominal.with_changes(**fixed), window, sigma, backend, friction,
                         keep=keep)
        final.inner_iters, final.a_best = 8, states
        final.sim_seconds, final.plant_steps = prob.sim_seconds, prob.plant_steps
        theta = np.log(np.array([float(getattr(current, k)) for k in rest]) / final.nom)
        nfev = sol.nfev
        prob = final
        sol = scipy.optimize.least_squares(prob.fun, theta, jac=prob.jac,
                                           bounds=_log_bounds(rest, rec, nominal),
                                           method="trf", x_scale=1.0, max_nfev=max_nfev,
                                           xtol=1e-8, ftol=1e-10)
        sol.nfev += nfev
        prob.fun(sol.x)
        current = prob.params_of(sol.x).with_changes(**{n: float(getattr(current, n)) for n in thresholds})
        states = prob._cache[sol.x.tobytes()][0]
        s2 = residual_variance()
        jw = rest_jacobian()
    # intervals: a bootstrap over windows of the linearised fit (module docstring)
    nw = prob.nw if prob is not None else _Problem(rec, names, nominal, window, sigma, backend, friction).nw
    n_rest = len(rest)
    if jw is not None:
        hw = _hessians(jw, nw)
        g0 = np.einsum("wmn,wm->wn", jw, prob.residual_windows(sol.x))
    else:
        hw, g0 = np.zeros((nw, 0, 0)), np.zeros((nw, 0))
    logs = np.concatenate([np.linspace(-math.log(max_spread), -0.1, 9), np.linspace(-0.08, 0.08, 17),
                           np.linspace(0.1, math.log(max_spread), 9)])
    centre = 16
    profiles = {}
    for name in thresholds:
        if name not in flat:
            r, _ = _profile_windows(rec, name, current, np.exp(logs), window, sigma, backend, friction,
                                    states, keep=keep)
            profiles[name] = _reduce(r, jw)
    rng = np.random.default_rng(0)
    weights = np.vstack([np.ones(nw), rng.multinomial(nw, np.full(nw, 1.0 / nw), size=n_boot)]).astype(float)
    picks, costs, delta = _window_bootstrap(profiles, centre, hw, g0, weights)
    # window phase: the fit on windows shifted by a third and two thirds of a window
    live = [n for n in thresholds if n not in flat]
    shifts = [_phase_refit(rec, rest, live, current, nominal, window, sigma, backend, friction,
                           int(round(k * prob.w / 3)) if prob is not None else 0, logs, max_nfev)
              for k in (1, 2)] if phases else []
    phase_sd = {n: math.sqrt(float(np.mean([d[n] ** 2 for d in shifts]))) if shifts else 0.0
                for n in rest + live}
    for name in thresholds:
        value = float(getattr(current, name))
        if name in flat:
            estimates[name] = Estimate(
                name, value, math.nan, math.nan, False, "the cost changes by less than 3.84 residual "
                f"variances over x{max_spread:g} either way (never exercised by this recording)")
            continue
        cost, boot = costs[name], logs[picks[name][1:]]
        inside = np.flatnonzero(cost <= cost.min() + 3.84 * s2)
        sd = float(np.std(boot))  # no phase term: the bootstrap already redraws the deciding windows
        lo = min(logs[inside[0]], float(np.percentile(boot, 2.5)), -Z95 * sd, -0.005)
        hi = max(logs[inside[-1]], float(np.percentile(boot, 97.5)), Z95 * sd, 0.005)
        ok = lo > logs[0] and hi < logs[-1] and hi - lo <= math.log(max_spread)
        note = "" if ok else ("the 95 % interval (profile and window bootstrap), "
                              f"x{math.exp(lo):.3g} ... x{math.exp(hi):.3g} of the estimate, spans more than "
                              f"a factor {max_spread:g}: the data do not determine it")
        estimates[name] = Estimate(name, value, value * math.exp(lo), value * math.exp(hi), ok, note)
    if jw is not None:
        jac = jw.reshape(-1, n_rest)
        evals, evecs = np.linalg.eigh(jac.T @ jac)
        tol = 1e-10 * max(float(evals.max()), 1e-300)
        cov = s2 * (evecs[:, evals > tol] / evals[evals > tol]) @ evecs[:, evals > tol].T
        null = evecs[:, evals <= tol]
        near = evecs[:, evals <= 1e6 * tol]  # condition number above 1e8: near-singular
        boot_sd = np.std(delta[1:], axis=0)
        for j, name in enumerate(rest):
            value = float(getattr(current, name))
            boot = float(boot_sd[j]) if np.isfinite(boot_sd[j]) else math.inf
            std = math.hypot(max(math.sqrt(max(cov[j, j], 0.0)), boot), phase_sd[name])
            weak = null.size and float(np.max(np.abs(null[j]))) > 0.1
            kink = bool(prob.one_sided[prob.names.index(name)])
            half = min(Z95 * std, 700.0)  # exp() of it stays finite (a near-singular fit)
            ok = not weak and not kink and 0 < std and 2 * half <= math.log(max_spread)
            note = "" if ok else ("the data do not move the fit (singular Jacobian)" if weak or std == 0 else
                                  "the fit changes one way only (the data bound it on one side: a kink of "
                                  "the cost, e.g. where the stuck load would start to slip)" if kink else
                                  f"the 95 % interval spans more than a factor {max_spread:g}" +
                                  (" (near-singular Jacobian: the data hardly move it)" if near.size and
                                   float(np.max(np.abs(near[j]))) > 0.1 else ""))
            estimates[name] = Estimate(name, value, value * math.exp(-half), value * math.exp(half), ok, note)
    else:
        evals = np.zeros(0)
    estimates = {n: estimates[n] for n in names}
    fitted = current
    prob = prob or _Problem(rec, names, nominal, window, sigma, backend, friction)
    a_opt = states if states is not None and states.size == 3 * prob.nw else np.zeros(3 * prob.nw)
    nfev = int(sol.nfev) if sol is not None else 0
    sim = prob.simulate([fitted], [prob._states(a_opt)])
    res = np.stack([sim[0] - prob.p_meas, sim[1] - prob.z_meas])
    res_scaled = prob._residuals(sim)
    return FitResult(
        estimates=estimates, params=fitted,
        residual_rms={"p": float(np.sqrt(np.mean(res[0] ** 2))), "z": float(np.sqrt(np.mean(res[1] ** 2)))},
        noise={"p": sigma[0], "z": sigma[1]}, windows=prob.starts, simulated=sim,
        singular_values=np.sqrt(np.clip(evals[::-1], 0, None)), cost=float(np.sum(res_scaled ** 2) / 2),
        nfev=nfev,
        seconds_simulating=prob.sim_seconds, plant_steps=prob.plant_steps,
        info={"window_samples": prob.w, "residual_variance": s2, "states": a_opt,
              "bootstrap_replicates": n_boot,
              "bootstrap_step": dict(zip(rest, map(float, delta[0]), strict=True)),
              "profiles": {n: (logs, costs[n], logs[picks[n]]) for n in costs},
              "phase_shifts": shifts, "phase_sd": phase_sd,
              "outlier_windows": [] if keep is None else [int(i) for i in np.flatnonzero(~keep)],
              "boot_sd": dict(zip(rest, map(float, np.std(delta[1:], axis=0)), strict=True)),
              "status": sol.message if sol is not None else "thresholds only"},
    )
