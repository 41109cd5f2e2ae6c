"""Tracking metrics shared by the thesis reproduction and the RL benchmark.

Every metric is a pure function over arrays sampled on one time grid (or a
``pma_gym.rollout.Trajectory``); ``summarize`` gathers them into one flat dict. Definitions:

* error ``e = y - y_d`` in output units (m or rad), ``|e|`` its magnitude.
* **settled at t** (band ``b``, hold ``h``): ``|e| <= b`` at every sample in ``[t, t + h]``. A
  window cut short by the end of the run counts if it holds to the end.
* **onset time**: the first sample time at which the error is settled, searching from
  ``t = 0`` (NaN if never). The thesis calls it "the set point is reached after ...".
* **disturbance window** of a step at ``ts``: ``[ts, next step)`` (the last one runs to the end).
  **peak error**: the largest ``|e|`` in the window, signed value and time kept.
  **recovery time**: ``t_r - ts`` where ``t_r`` is the first settled time at or after the peak
  (0 when the peak stays inside the band; NaN if the error never settles in the window).
* **max error after settling**: the largest ``|e|`` after the onset, outside the intervals
  ``[ts, t_r]`` of every disturbance (the hunting / stick-phase error the thesis reports).
* **RMS error after onset**: over samples with ``t >= onset`` (NaN without onset).
* voltage: RMS, max ``|U|`` and total variation ``sum |U[k+1] - U[k]|`` (chattering).
* **stick fraction**: fraction of samples in the Karnopp stick phase.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np


def _arr(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


def rms(x: Any) -> float:
    """Root mean square of the samples (NaN when empty)."""
    x = _arr(x)
    return float(np.sqrt(np.mean(x**2))) if x.size else math.nan


def settled_mask(t: Any, err: Any, band: float, hold: float) -> np.ndarray:
    """Boolean per sample: ``|e| <= band`` on every sample of ``[t_k, t_k + hold]``."""
    t, inside = _arr(t), np.abs(_arr(err)) <= band
    n = t.size
    # index of the first sample outside the band at or after k (n if none)
    own = np.where(inside, n, np.arange(n))
    next_out = np.minimum.accumulate(own[::-1])[::-1] if n else own
    t_ext = np.append(t, np.inf)
    return inside & (t_ext[next_out] > t + hold)


def first_settled_time(t: Any, err: Any, band: float, hold: float, start: float = 0.0) -> float:
    """First sample time ``>= start`` at which the error is settled (NaN if never)."""
    t = _arr(t)
    ok = settled_mask(t, err, band, hold) & (t >= start)
    idx = np.flatnonzero(ok)
    return float(t[idx[0]]) if idx.size else math.nan


def onset_time(t: Any, err: Any, band: float, hold: float) -> float:
    """Time the error first enters the band and stays there for ``hold`` seconds (NaN if never)."""
    return first_settled_time(t, err, band, hold, start=float(_arr(t)[0]) if np.size(t) else 0.0)


def disturbance_response(
    t: Any, err: Any, step_times: Sequence[float], band: float, hold: float
) -> list[dict[str, float]]:
    """Per step time ``ts``: ``t_step``, ``peak_error`` (signed), ``peak_abs_error``, ``peak_time``
    and ``recovery_time`` (see the module docstring)."""
    t, err = _arr(t), _arr(err)
    settled = settled_mask(t, err, band, hold)
    out = []
    ends = list(step_times[1:]) + [math.inf]
    for ts, te in zip(step_times, ends, strict=False):
        idx = np.flatnonzero((t >= ts) & (t < te))
        if idx.size == 0:
            out.append(dict(t_step=float(ts), peak_error=math.nan, peak_abs_error=math.nan,
                            peak_time=math.nan, recovery_time=math.nan))
            continue
        k = idx[np.argmax(np.abs(err[idx]))]
        if np.abs(err[k]) <= band:
            rec = 0.0
        else:
            after = idx[(idx >= k) & settled[idx]]
            rec = float(t[after[0]] - ts) if after.size else math.nan
        out.append(dict(t_step=float(ts), peak_error=float(err[k]), peak_abs_error=float(abs(err[k])),
                        peak_time=float(t[k]), recovery_time=rec))
    return out


def settled_max_error(
    t: Any, err: Any, onset: float, disturbances: Sequence[dict[str, float]]
) -> float:
    """Largest ``|e|`` after ``onset`` outside every ``[t_step, t_step + recovery_time]`` (NaN if
    there is no onset or no such sample; an unrecovered disturbance excludes the rest of its window)."""
    t, err = _arr(t), _arr(err)
    if not np.isfinite(onset):
        return math.nan
    keep = t >= onset
    steps = [d["t_step"] for d in disturbances]
    ends = steps[1:] + [math.inf]
    for d, te in zip(disturbances, ends, strict=False):
        rec = d["recovery_time"]
        t_end = d["t_step"] + rec if np.isfinite(rec) else te
        keep &= ~((t >= d["t_step"]) & (t <= t_end))
    return float(np.max(np.abs(err[keep]))) if keep.any() else math.nan


def total_variation(u: Any) -> float:
    """Total variation sum |U[k+1] - U[k]| of the command (larger = more chattering), V."""
    u = _arr(u)
    return float(np.sum(np.abs(np.diff(u)))) if u.size > 1 else 0.0


def segment_stats(t: Any, err: Any, u: Any, boundaries: Sequence[float]) -> list[dict[str, float]]:
    """Per interval between consecutive ``boundaries``: mean |U|, max |U|, RMS and max |e|."""
    t, err, u = _arr(t), _arr(err), _arr(u)
    out = []
    for a, b in zip(boundaries[:-1], boundaries[1:], strict=False):
        m = (t >= a) & (t < b)
        out.append(dict(
            t0=float(a), t1=float(b),
            mean_abs_u=float(np.mean(np.abs(u[m]))) if m.any() else math.nan,
            max_abs_u=float(np.max(np.abs(u[m]))) if m.any() else math.nan,
            rms_error=rms(err[m]),
            max_abs_error=float(np.max(np.abs(err[m]))) if m.any() else math.nan,
        ))
    return out


def summarize(
    traj: Any = None,
    band: float = 1e-4,
    hold: float = 0.1,
    *,
    t: Any = None,
    error: Any = None,
    u: Any = None,
    stick: Any = None,
    step_times: Sequence[float] | None = None,
    terminated: bool | None = None,
) -> dict[str, Any]:
    """All metrics of one run as a flat dict (the reproduction's and the benchmark's rows).

    Pass a ``Trajectory`` or the arrays ``t, error, u`` (+ ``stick``, ``step_times``,
    ``terminated``); keyword arrays override the trajectory's. ``band`` is in output units
    (1e-4 m for the length plant, 1e-2 rad for the joint are the thesis-scale choices).

    Keys: ``onset_time``, ``rms_error`` (whole run), ``rms_error_after_onset``,
    ``max_error_after_onset``, ``settled_max_error``, ``peak_error_k`` / ``peak_time_k`` /
    ``recovery_time_k`` for each step k = 1.., ``rms_u``, ``max_abs_u``, ``total_variation_u``,
    ``mean_abs_u_seg_k`` for each interval between steps (k = 0 before the first),
    ``stick_fraction``, ``terminated``, ``duration``, ``band``, ``hold``.
    """
    if not (np.isfinite(band) and band > 0):
        raise ValueError(f"band = {band!r} must be a positive number (output units)")
    if not (np.isfinite(hold) and hold >= 0):
        raise ValueError(f"hold = {hold!r} s must be a number >= 0")
    if traj is not None:
        t = traj.t if t is None else t
        error = traj.error if error is None else error
        u = traj.u if u is None else u
        stick = traj.stick if stick is None else stick
        step_times = traj.step_times if step_times is None else step_times
        terminated = traj.terminated if terminated is None else terminated
    if t is None or error is None or u is None:
        raise ValueError("summarize needs a Trajectory or the arrays t, error and u")
    t, err, u = _arr(t), _arr(error), _arr(u)
    if not (t.shape == err.shape == u.shape and t.ndim == 1):
        raise ValueError(f"t, error, u must be 1-D of one length, got {t.shape}, {err.shape}, {u.shape}")
    steps = [float(s) for s in (step_times or []) if t[0] < s <= t[-1]]
    onset = onset_time(t, err, band, hold)
    dist = disturbance_response(t, err, steps, band, hold)
    after = t >= onset if np.isfinite(onset) else np.zeros_like(t, dtype=bool)
    out: dict[str, Any] = dict(
        duration=float(t[-1] - t[0]),
        band=float(band),
        hold=float(hold),
        onset_time=onset,
        rms_error=rms(err),
        rms_error_after_onset=rms(err[after]) if after.any() else math.nan,
        max_error_after_onset=float(np.max(np.abs(err[after]))) if after.any() else math.nan,
        settled_max_error=settled_max_error(t, err, onset, dist),
    )
    for k, d in enumerate(dist, start=1):
        out[f"peak_error_{k}"] = d["peak_error"]
        out[f"peak_time_{k}"] = d["peak_time"]
        out[f"recovery_time_{k}"] = d["recovery_time"]
    out.update(rms_u=rms(u), max_abs_u=float(np.max(np.abs(u))), total_variation_u=total_variation(u))
    for k, s in enumerate(segment_stats(t, err, u, [t[0], *steps, math.inf])):
        out[f"mean_abs_u_seg_{k}"] = s["mean_abs_u"]
    out["stick_fraction"] = float(np.mean(_arr(stick))) if stick is not None and np.size(stick) else 0.0
    out["terminated"] = bool(terminated) if terminated is not None else False
    return out
