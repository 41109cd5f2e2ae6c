"""Approximate 95 % intervals of a fit (the method: ``pma_gym.sysid.fit``): the linearised
profiles of the thresholds, the bootstrap over windows, and each parameter's interval and
identifiability from them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pma_gym.params import PMAParams
from pma_gym.sysid.problem import eig_psd, solve_psd

Z95 = 1.959963984540054


@dataclass
class Estimate:
    """One fitted parameter: value, approximate 95 % interval, and whether the data identify it."""

    name: str
    value: float
    low: float
    high: float
    identifiable: bool
    note: str = ""


def reduce_windows(r: np.ndarray, jw: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Per-window costs (K, nw) and gradients J_w^T r (K, nw, n) of profile residuals r (K, nw, M),
    J_w (nw, M, n) the other parameters' reduced Jacobian of each window (None: no others)."""
    c = np.sum(r * r, axis=2)
    if jw is None:
        return c, np.zeros(c.shape + (0,))
    return c, np.einsum("wmn,kwm->kwn", jw, r)


def hessians(jw: np.ndarray | None, nw: int) -> np.ndarray:
    """Gauss-Newton matrices J_w^T J_w of each window, (nw, n, n)."""
    return np.zeros((nw, 0, 0)) if jw is None else np.einsum("wmn,wmk->wnk", jw, jw)


def linearised_profile(c: np.ndarray, g: np.ndarray, hw: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Cost of each grid point with the windows weighted (B, nw) and the other parameters moved by
    one Gauss-Newton step: sum_w m_w c_w - G^T H^-1 G, G = sum_w m_w g_w, H = sum_w m_w H_w. (B, K)."""
    cb = weights @ c.T
    if g.shape[2] == 0:
        return cb
    gb = np.einsum("bw,kwn->bkn", weights, g)
    h = np.einsum("bw,wnl->bnl", weights, hw)
    return cb - np.einsum("bkn,bkn->bk", gb, solve_psd(h[:, None], gb))


def profile_cost(r: np.ndarray, jw: np.ndarray | None) -> np.ndarray:
    """The data's linearised profile (every window weighted 1) of residuals r (K, nw, M)."""
    return linearised_profile(*reduce_windows(r, jw), hessians(jw, r.shape[1]), np.ones((1, r.shape[1])))[0]


def window_bootstrap(profiles: dict[str, tuple[np.ndarray, np.ndarray]], centre: int, hw: np.ndarray,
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
        prof = linearised_profile(c, g, hw, weights)
        pick = np.argmin(prof, axis=1)
        picks[name], costs[name] = pick, prof[0]
        if g.shape[2]:
            gb = np.einsum("bw,kwn->bkn", weights, g)
            total = total + gb[rows, pick] - gb[:, centre]
    delta = -solve_psd(h, total) if g0.shape[1] else np.zeros((len(rows), 0))
    return picks, costs, delta


def threshold_estimate(name: str, value: float, cost: np.ndarray, boot: np.ndarray, logs: np.ndarray,
                       s2: float, max_spread: float) -> Estimate:
    """The interval of threshold ``name`` (estimate ``value``): at least its profile interval (grid
    ``logs`` points whose linearised profile ``cost`` is within 3.84 residual variances ``s2`` of
    the least), the bootstrap's 2.5 ... 97.5 % range of its picks ``boot`` and +-Z95 of their std."""
    inside = np.flatnonzero(cost <= cost.min() + 3.84 * s2)
    sd = float(np.std(boot))  # no phase term: the bootstrap already redraws the deciding windows
    lo = min(logs[inside[0]], float(np.percentile(boot, 2.5)), -Z95 * sd, -0.005)
    hi = max(logs[inside[-1]], float(np.percentile(boot, 97.5)), Z95 * sd, 0.005)
    ok = lo > logs[0] and hi < logs[-1] and hi - lo <= math.log(max_spread)
    note = "" if ok else ("the 95 % interval (profile and window bootstrap), "
                          f"x{math.exp(lo):.3g} ... x{math.exp(hi):.3g} of the estimate, spans more than "
                          f"a factor {max_spread:g}: the data do not determine it")
    return Estimate(name, value, value * math.exp(lo), value * math.exp(hi), ok, note)


def unexercised(name: str, value: float, max_spread: float) -> Estimate:
    """A threshold whose profile is flat over x1/max_spread ... x max_spread: never exercised."""
    return Estimate(name, value, math.nan, math.nan, False, "the cost changes by less than 3.84 residual "
                    f"variances over x{max_spread:g} either way (never exercised by this recording)")


def smooth_estimates(rest: list[str], current: PMAParams, jw: np.ndarray, s2: float, delta: np.ndarray,
                     phase_sd: dict[str, float], one_sided: dict[str, bool],
                     max_spread: float) -> tuple[dict[str, Estimate], np.ndarray]:
    """The intervals of the smooth parameters ``rest`` (estimates in ``current``): the larger of
    s^2 (J^T J)^+ (J the reduced Jacobian ``jw``) and the bootstrap's spread of the steps ``delta``
    (row 0 the data's), the phase term added in quadrature. Returns them and the eigenvalues of J^T J."""
    jac = jw.reshape(-1, len(rest))
    evals, evecs, tol = eig_psd(jac.T @ jac)
    cov = s2 * (evecs[:, evals > tol] / evals[evals > tol]) @ evecs[:, evals > tol].T
    null = evecs[:, evals <= tol]
    near = evecs[:, evals <= 1e6 * tol]  # condition number above 1e8: near-singular
    boot_sd = np.std(delta[1:], axis=0)
    out = {}
    for j, name in enumerate(rest):
        value = float(getattr(current, name))
        boot = float(boot_sd[j]) if np.isfinite(boot_sd[j]) else math.inf
        std = math.hypot(max(math.sqrt(max(cov[j, j], 0.0)), boot), phase_sd[name])
        weak = null.size and float(np.max(np.abs(null[j]))) > 0.1
        kink = one_sided[name]
        half = min(Z95 * std, 700.0)  # exp() of it stays finite (a near-singular fit)
        ok = not weak and not kink and 0 < std and 2 * half <= math.log(max_spread)
        note = "" if ok else ("the data do not move the fit (singular Jacobian)" if weak or std == 0 else
                              "the fit changes one way only (the data bound it on one side: a kink of "
                              "the cost, e.g. where the stuck load would start to slip)" if kink else
                              f"the 95 % interval spans more than a factor {max_spread:g}" +
                              (" (near-singular Jacobian: the data hardly move it)" if near.size and
                               float(np.max(np.abs(near[j]))) > 0.1 else ""))
        out[name] = Estimate(name, value, value * math.exp(-half), value * math.exp(half), ok, note)
    return out, evals
