"""The thesis claims (docs/model.md section 3), each with the check of it against the runs."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pma_gym.apps.reproduce.experiments import Experiment
from pma_gym.rollout import Trajectory


@dataclass(frozen=True)
class Claim:
    """A thesis statement and how it is checked against the runs."""

    experiment: int
    text: str
    check: Callable[[dict[str, dict], dict[str, Trajectory]], tuple[str, bool]]  # (summaries, runs)
    note: str = ""  # printed when the claim does not hold: what else is known about it


def _u_window(tr: Trajectory, t0: float, t1: float) -> np.ndarray:
    return tr.u[(tr.t >= t0) & (tr.t < t1)]


def _max_diff(a: Trajectory, b: Trajectory, what: str) -> float:
    n = min(len(a.t), len(b.t))
    return float(np.max(np.abs(getattr(a, what)[:n] - getattr(b, what)[:n])))


def _stick_error(tr: Trajectory, onset: float) -> float:
    m = tr.stick & (tr.t >= onset) if np.isfinite(onset) else tr.stick
    return float(np.max(np.abs(tr.error[m]))) if m.any() else math.nan


def _within(x: float, lo: float, hi: float) -> bool:
    return bool(np.isfinite(x) and lo <= x <= hi)


def _approx(measured: float, claimed: float, factor: float = 1.5) -> bool:
    """A value read off a thesis plot holds within ``factor`` (1.5; 3 for '~' order-of-magnitude claims)."""
    return bool(np.isfinite(measured) and claimed / factor <= abs(measured) <= claimed * factor)


def _exp1_onset(S, T):
    vals = {m: S[f"thesis-1-{m}kg"]["onset_time"] for m in ("1.0", "1.5")}
    ok = all(_approx(v, 0.3) for v in vals.values())
    return ", ".join(f"{m} kg: {v:.3f} s" for m, v in vals.items()), ok


def _exp1_onset_light(S, T):
    v = S["thesis-1-0.5kg"]["onset_time"]
    return f"0.5 kg: {v:.3f} s", _approx(v, 0.5)


def _exp1_error(masses: tuple[str, ...], claimed: float):
    def check(S, T):
        vals = {m: S[f"thesis-1-{m}kg"]["settled_max_error"] for m in masses}
        ok = all(_approx(v, claimed, 3.0) for v in vals.values())
        return ", ".join(f"{m} kg: {v:.2e} m" for m, v in vals.items()), ok
    return check


def _exp1_stick(S, T):
    parts, ok = [], True
    for m in ("0.5", "1.0", "1.5"):
        tr = T[f"thesis-1-{m}kg"]
        after = tr.t >= 1.0
        k = np.flatnonzero(after)[np.argmax(np.abs(tr.error[after]))]
        parts.append(f"{m} kg: {'stick' if tr.stick[k] else 'slip'} at t = {tr.t[k]:.2f} s")
        ok &= bool(tr.stick[k])
    return "largest error from 1 s on: " + "; ".join(parts), ok


def _exp2_peaks(S, T):
    s = S["thesis-2"]
    short, elong = -s["peak_error_1"] * 1e3, s["peak_error_2"] * 1e3
    return f"shortens {short:.2f} mm, elongates {elong:.2f} mm", _approx(short, 2.0) and _approx(elong, 1.3)


def _recovery(key: str, claimed: float):
    def check(S, T):
        s = S[key]
        r = [s.get(f"recovery_time_{k}", math.nan) for k in (1, 2)]
        return (f"back within {s['band']:g} after {r[0]:.3f} s and {r[1]:.3f} s",
                all(_approx(x, claimed) for x in r))
    return check


def _exp2_u(S, T):
    tr = T["thesis-2"]
    a, b = (np.abs(_u_window(tr, t, t + 0.5)) for t in (3.0, 6.0))
    return (f"in the 0.5 s after the step: max |U| {a.max():.2f} V (reduction) vs {b.max():.2f} V (raise); "
            f"mean |U| {a.mean():.3f} V vs {b.mean():.3f} V"), bool(a.max() < b.max())


def _exp3_vs_2(S, T):
    s2, s3 = S["thesis-2"], S["thesis-3"]
    p = [abs(s3[f"peak_error_{k}"]) / abs(s2[f"peak_error_{k}"]) for k in (1, 2)]
    r = [s3[f"recovery_time_{k}"] / s2[f"recovery_time_{k}"] for k in (1, 2)]
    return (f"peak errors {abs(s3['peak_error_1']) * 1e3:.2f} / {abs(s3['peak_error_2']) * 1e3:.2f} mm "
            f"= {p[0]:.2f} / {p[1]:.2f} of exp 2; recovery {r[0]:.2f} / {r[1]:.2f} of exp 2"), all(
        x > 0.67 for x in p + r)


def _smoother(key: str, ref: str):
    def check(S, T):
        a, b = S[key]["total_variation_u"], S[ref]["total_variation_u"]
        ja = int(np.sum(np.abs(np.diff(T[key].u)) > 0.05))
        jb = int(np.sum(np.abs(np.diff(T[ref].u)) > 0.05))
        return (f"total variation of U {a:.2f} V vs {b:.2f} V in {ref}; "
                f"{ja} vs {jb} jumps of U above 0.05 V per step"), bool(a < b)
    return check


def _exp4_small(S, T):
    tr = T["thesis-4"]
    m = ((tr.t >= 1.5) & (tr.t < 3.0)) | ((tr.t >= 4.5) & (tr.t < 6.0)) | (tr.t >= 7.5)
    e = float(np.max(np.abs(tr.error[m])))
    return f"max |e| from 1.5 s after the start and after each step: {e:.1e} m", bool(e <= 3e-8)


def _exp6_peak(k: int, claimed: float, what: str):
    def check(S, T):
        a = abs(S["thesis-6"][f"peak_error_{k}"])
        return f"{a:.3f} rad at the {what}", _approx(a, claimed)
    return check


def _settled(key: str, hi: float, unit: str):
    def check(S, T):
        e = S[key]["settled_max_error"]
        return f"max error after onset outside the disturbances {e:.3g} {unit}", _within(e, 0.0, hi)
    return check


def _onset(key: str, claimed: float):
    def check(S, T):
        v = S[key]["onset_time"]
        return f"{v:.3f} s (band {S[key]['band']:g})", _approx(v, claimed)
    return check


def _exp7_peak(S, T):
    a = abs(S["thesis-7"]["peak_error_1"])
    return f"{a:.3f} rad", _approx(a, 0.1)


def _supply(key: str, nominal: str, larger: bool):
    def check(S, T):
        s, s0 = S[key], S[nominal]
        ratio = s["mean_abs_u_seg_1"] / s0["mean_abs_u_seg_1"]
        da = _max_diff(T[key], T[nominal], "y")
        dp = _max_diff(T[key], T[nominal], "p") / 1e5
        ok = (ratio > 1.0 if larger else ratio < 1.0) and da < 0.01 and dp < 0.05
        return (f"mean |U| in 3-6 s is {ratio:.2f} x the run without steps; angle differs by at most "
                f"{da:.1e} rad, pressure by {dp:.1e} bar"), ok
    return check


def _exp11(S, T):
    da = _max_diff(T["thesis-11"], T["nominal-8"], "y")
    ratio = S["thesis-11"]["mean_abs_u_seg_1"] / S["nominal-8"]["mean_abs_u_seg_1"]
    return (f"angle differs from the run without steps by at most {da:.1e} rad; mean |U| in 3-6 s "
            f"x{ratio:.2f}"), bool(da < 0.01)


def _exp13(S, T):
    a, b = S["thesis-13"], S["thesis-12"]
    ok = a["total_variation_u"] > b["total_variation_u"] and a["rms_error"] > b["rms_error"]
    return (f"total variation of U {a['total_variation_u']:.0f} V vs {b['total_variation_u']:.0f} V "
            "(exp 12); "
            f"RMS error {a['rms_error']:.4f} vs {b['rms_error']:.4f} rad"), ok


def _fthr(S, T):
    keys = ("thesis-14", "thesis-12", "thesis-15")  # F_thr 0.15, 0.5, 1.0 N
    st = [_stick_error(T[k], 1.0) for k in keys]
    rm = [S[k]["rms_error"] for k in keys]
    ok = st[0] < st[1] < st[2] and rm[0] < rm[1] < rm[2]
    return (f"F_thr 0.15 / 0.5 / 1.0 N: max error in stick (from 1 s) {st[0]:.4f} / {st[1]:.4f} / "
            f"{st[2]:.4f} rad, RMS error {rm[0]:.4f} / {rm[1]:.4f} / {rm[2]:.4f} rad"), ok


CLAIMS: tuple[Claim, ...] = (
    Claim(1, "set point reached after 0.3 s for 1.0 and 1.5 kg", _exp1_onset),
    Claim(1, "set point reached after 0.5 s for 0.5 kg (slight oscillation)", _exp1_onset_light,
          "the oracle inverse gives the same error poles for every mass: the approach does not depend on it"),
    Claim(1, "afterwards max error ~1e-5 m (1.0, 1.5 kg)", _exp1_error(("1.0", "1.5"), 1e-5),
          "stick-slip hunting of ~1e-4 m; the independent re-implementation (docs/model.md 3.3) shows "
          "the same"),
    Claim(1, "afterwards max error ~1e-4 m (0.5 kg)", _exp1_error(("0.5",), 1e-4)),
    Claim(1, "the largest error occurs in stick", _exp1_stick),
    Claim(2, "muscle shortens 2 mm at the load reduction, elongates 1.3 mm at the raise", _exp2_peaks),
    Claim(2, "each disturbance compensated after about 0.35 s", _recovery("thesis-2", 0.35)),
    Claim(2, "set point reached after about 0.3 s", _onset("thesis-2", 0.3)),
    Claim(2, "the control signal is smaller at the reduction", _exp2_u,
          "the peak is larger, the mean over the 0.5 s after the step smaller"),
    Claim(3, "errors and compensation times at the load steps not much smaller than in exp 2", _exp3_vs_2),
    Claim(3, "the control signal is smoother than in exp 2", _smoother("thesis-3", "thesis-2"),
          "fewer jumps, but the sinusoid's own motion adds variation"),
    Claim(4, "error after onset and after each disturbance ~1e-8 m (at most)", _exp4_small),
    Claim(4, "signals very smooth (smoother than exp 2)", _smoother("thesis-4", "thesis-2")),
    Claim(6, "error at the mass reduction 0.15 rad", _exp6_peak(1, 0.15, "reduction")),
    Claim(6, "error at the mass raise 0.07 rad", _exp6_peak(2, 0.07, "raise")),
    Claim(6, "otherwise the error is at most 0.02 rad", _settled("thesis-6", 0.02, "rad")),
    Claim(6, "onset 0.25 s", _onset("thesis-6", 0.25)),
    Claim(7, "error at the load reduction 0.1 rad", _exp7_peak),
    Claim(7, "compensated after 0.7 s", lambda S, T: (
        f"back within 0.01 rad after {S['thesis-7']['recovery_time_1']:.3f} s",
        _approx(S["thesis-7"]["recovery_time_1"], 0.7)),
          "faster here; the peak (0.07 rad) matches the independent re-implementation of docs/model.md 3"),
    Claim(8, "lower supply pressure needs a larger |U|; angle and pressure barely change",
          _supply("thesis-8", "nominal-8", True)),
    Claim(9, "higher supply pressure needs a smaller |U|; angle and pressure barely change",
          _supply("thesis-9", "nominal-8", False)),
    Claim(10, "higher supply pressure needs a smaller |U|; angle and pressure barely change",
          _supply("thesis-10", "nominal-10", False)),
    Claim(11, "no significant change (temperature step)", _exp11),
    Claim(13, "a high velocity threshold makes U chatter more and raises the error", _exp13),
    Claim(14, "stick-phase error and wave-like deviations grow with F_thr (exp 14, 12, 15)", _fthr),
    Claim(15, "stick-phase error and wave-like deviations grow with F_thr (exp 14, 12, 15)", _fthr),
)


def evaluate_claims(
    experiments: Sequence[Experiment], trajs: dict[str, Trajectory], summ: dict[str, dict], notes: bool = True
) -> list[dict[str, Any]]:
    """One row per claim of the selected experiments; ``notes`` (written for the thesis valve) are
    attached to the claims that do not hold."""
    nums = {e.number for e in experiments}
    rows = []
    for c in CLAIMS:
        if c.experiment in nums:
            measured, holds = c.check(summ, trajs)
            rows.append(dict(experiment=c.experiment, claim=c.text, measured=measured, holds=bool(holds),
                             note=c.note if notes and not holds else ""))
    return rows
