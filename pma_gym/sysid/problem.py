"""The multiple-shooting problem of one recording: residuals, start-state fits and the batched
Jacobian (``Problem``), and what the problems of one fit share (``FitSetup``).

The method is described in ``pma_gym.sysid.fit``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from pma_gym.params import PMAParams
from pma_gym.sysid.data import Recording
from pma_gym.sysid.simulate import param_table, simulate_windows

FITTABLE = ("c", "chi", "K", "C", "F_thr", "zdot_thr", "ms", "h", "f")
THRESHOLDS = ("F_thr", "zdot_thr")


def _local_fit(x: np.ndarray, starts: np.ndarray, dt: float, k: int,
               degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope at each start of a polynomial fitted to the ``k`` samples from there on."""
    tau = np.arange(k) * dt
    basis = np.vander(tau, degree + 1, increasing=True)
    seg = x[np.minimum(starts[:, None] + np.arange(k), len(x) - 1)]
    coef = np.linalg.lstsq(basis, seg.T, rcond=None)[0]
    return coef[0], (coef[1] if degree >= 1 else np.zeros_like(coef[0]))


def scaled(par: PMAParams, name: str, factor: float) -> PMAParams:
    """``par`` with its ``name`` times ``factor``."""
    return par.with_changes(**{name: float(getattr(par, name)) * factor})


def eig_psd(h: np.ndarray, rtol: float = 1e-10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of stacks of symmetric positive semi-definite H (..., n, n), and
    the level (..., 1) up to which an eigenvalue counts as zero: ``rtol`` times the largest.

    A direction of H below it is one the data do not move (a load that barely moves leaves the
    Gauss-Newton matrix singular).
    """
    evals, evecs = np.linalg.eigh(h)
    return evals, evecs, rtol * np.maximum(np.max(np.abs(evals), axis=-1, keepdims=True), 1e-300)


def solve_psd(h: np.ndarray, b: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """x = H^+ b for stacks of symmetric positive semi-definite H (..., n, n) and b (..., n).

    The pseudo-inverse (``eig_psd``) gives a direction the data do not move no step, instead of
    the LinAlgError (or the huge step) of ``np.linalg.solve``.
    """
    evals, evecs, tol = eig_psd(h, rtol)
    inv = np.where(evals > tol, 1.0 / np.where(evals > tol, evals, 1.0), 0.0)
    coef = np.einsum("...nk,...n->...k", evecs, b) * inv
    return np.einsum("...nk,...k->...n", evecs, coef)


class Problem:
    """Residuals and the batched Jacobian of the multiple-shooting fit of one recording.

    The parameters ``names`` are unknowns theta, log-ratios to ``nominal``; every window's start
    state is fitted inside each evaluation (``fun``), in units a (3 per window) about the local
    polynomial guesses (``states``). The last evaluation is cached (``fun``, ``start_states``).
    """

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

    def states(self, a: np.ndarray) -> np.ndarray:
        a = a.reshape(self.nw, 3)
        return np.array([self.p_guess + self.sigma[0] * a[:, 0], self.z_guess + self.sigma[1] * a[:, 1],
                         self.v_guess + self.sv * a[:, 2]])

    def residuals(self, sim: np.ndarray) -> np.ndarray:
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
        a, r = self.state_steps(self.params_of(theta), self.a_best, 12)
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

    def state_steps(self, par: PMAParams, a: np.ndarray, iters: int) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Newton on every window's start state at fixed parameters (batched, damped).

        Returns the best start states found and the residuals (2, W+1, nw) there.
        """
        best_a, best_r = self.state_steps_many([par], a[None], iters)
        return best_a[0], best_r[:, :, 0]

    def state_steps_many(self, pars: list[PMAParams], a: np.ndarray,
                         iters: int) -> tuple[np.ndarray, np.ndarray]:
        """``state_steps`` for K parameter sets at once: a (K, 3*nw) -> best (K, 3*nw), (2, W+1, K, nw).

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
                states.append(self.states(cur[j].ravel()))
                for k in range(3):
                    for sgn in (1.0, -1.0):
                        aa = cur[j].copy()
                        aa[:, k] += sgn * self.h_state * mask[:, k]
                        states.append(self.states(aa.ravel()))
            r = self.residuals(self.simulate(sets, states)).reshape(2, self.w + 1, n_sets, 7, nw)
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
            a, r = self.state_steps(self.params_of(theta), self.a_best, self.inner_iters)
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
        a = self.start_states(theta)
        base = self.states(a)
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
                states.append(self.states(aa))
        sets.append(par)
        states.append(base)
        sim = self.simulate(sets, states)
        r = self.residuals(sim).reshape(2, self.w + 1, len(sets), self.nw)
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

    def start_states(self, theta: np.ndarray) -> np.ndarray:
        """The start states (3 nw) fitted at ``theta`` (``fun``'s; evaluated there unless it is the last)."""
        self.fun(theta)
        return self._cache[theta.tobytes()][0]

    def residual_variance(self, theta: np.ndarray) -> float:
        """Residual sum of squares at ``theta`` over the residual degrees of freedom (``dof``)."""
        r = self.fun(theta)
        return float(r @ r) / self.dof

    def theta_of(self, par: PMAParams) -> np.ndarray:
        """The unknowns of ``par``: log-ratios of its values of ``names`` to the nominal ones."""
        return np.log(np.array([float(getattr(par, k)) for k in self.names]) / self.nom)

    def start_from(self, states: np.ndarray | None) -> None:
        """Warm start the start-state fits from ``states`` (3 nw; ignored unless of that size)."""
        if states is not None and states.size == 3 * self.nw:
            self.a_best = states

    def count_from(self, other: Problem) -> None:
        """Go on counting simulation time and plant steps from ``other``'s."""
        self.sim_seconds, self.plant_steps = other.sim_seconds, other.plant_steps


@dataclass(frozen=True)
class FitSetup:
    """What the problems of one fit share: the recording, the nominal set the log-ratios refer to,
    the noise std of (p, z), the simulation backend and friction law, and the optimiser's budget."""

    rec: Recording
    nominal: PMAParams
    sigma: tuple[float, float]
    backend: str = "auto"
    friction: str = "karnopp"
    max_nfev: int = 60

    def problem(self, names: list[str], base: PMAParams, window: float, offset: int = 0,
                keep: np.ndarray | None = None) -> Problem:
        """The problem of ``names`` about ``base`` on windows of ``window`` s from sample ``offset``."""
        return Problem(self.rec, names, base, window, self.sigma, self.backend, self.friction, offset, keep)

    def solve(self, prob: Problem, theta: np.ndarray) -> Any:
        """``scipy.optimize.least_squares`` on ``prob`` from ``theta``, within ``log_bounds``."""
        return scipy.optimize.least_squares(prob.fun, theta, jac=prob.jac,
                                            bounds=log_bounds(prob.names, self.rec, self.nominal),
                                            method="trf", x_scale=1.0, max_nfev=self.max_nfev, xtol=1e-8,
                                            ftol=1e-10)

    def threshold_scan(self, name: str, base: PMAParams, factors: np.ndarray, window: float,
                       states: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """A quick scan of the cost in threshold ``name``: ``base`` with it times each factor (one
        batch).

        The start states are fitted at ``base`` and then held (biased towards ``base``; the stages'
        rescans). Returns the costs and those start states.
        """
        prob = self.problem([name], base, window)
        prob.start_from(states)  # else from the local polynomial guesses
        sets = [scaled(base, name, f) for f in factors]
        a = prob.start_states(np.zeros(1))
        r = prob.residuals(prob.simulate(sets, [prob.states(a)] * len(sets)))
        return np.sum(r.reshape(2, prob.w + 1, len(sets), prob.nw) ** 2, axis=(0, 1, 3)), a

    def profile_windows(self, name: str, base: PMAParams, factors: np.ndarray, window: float,
                        states: np.ndarray | None, offset: int = 0,
                        keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Profile of threshold ``name`` per window: ``base`` with it times each factor, the start
        states refitted for every factor (all factors in the same batches).

        Returns the residuals (K, nw, 2 (W+1)) and the start states of each factor (K, 3 nw).
        """
        prob = self.problem([name], base, window, offset, keep)
        a0 = states if states is not None and states.size == 3 * prob.nw else np.zeros(3 * prob.nw)
        sets = [scaled(base, name, f) for f in factors]
        best_a, best_r = prob.state_steps_many(sets, np.tile(a0, (len(sets), 1)), 3)
        return best_r.transpose(2, 3, 0, 1).reshape(len(sets), prob.nw, -1), best_a


def log_bounds(names: list[str], rec: Recording, nominal: PMAParams) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the fitted log-ratios: a factor 20 either way, and h no shorter than keeps the
    recorded lengths and z_min inside the force law's range (h/sqrt(3) above them; PMAParams
    refuses a set without): a recording that barely moves must not walk the fit out of it."""
    lo, hi = np.full(len(names), -math.log(20.0)), np.full(len(names), math.log(20.0))
    if "h" in names:
        shortest = 1.001 * math.sqrt(3.0) * max(float(nominal.z_min), float(np.max(rec.z)))
        lo[names.index("h")] = max(lo[names.index("h")], math.log(shortest / float(nominal.h)))
    return lo, hi
