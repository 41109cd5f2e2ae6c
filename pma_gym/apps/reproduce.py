"""``pma-gym reproduce``: the thesis' closed-loop experiments (section 5.4) and open-loop figures.

Runs every thesis scenario (``thesis-1-0.5kg`` ... ``thesis-15``) with the oracle flatness
controller (measured acceleration, poles -25 x3, as the thesis), and writes into ``--out``:

* ``exp_N.png``: the thesis' four panels over time (U; actual and desired output; error
  y - y_d; pressure). Experiment 1 overlays its three masses as Fig. 5.2 does.
* ``report.md``: per experiment the measured figures (``pma_gym.metrics.summarize``) and each
  claim of the thesis (docs/model.md section 3) beside the measured value, with whether it holds.
* ``metrics.csv`` (one row per run) and ``claims.csv`` (one row per claim).
* the chapter-4 open-loop and static figures (``pma_gym.apps.openloop``) unless ``--no-openloop``.

Comparison runs that some claims need (exp 8-11 against the same run without the parameter
steps; exp 3 against exp 2; exp 13-15 against exp 12) are added automatically.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pma_gym.apps.tables import write_csv
from pma_gym.metrics import summarize
from pma_gym.plants import PLANTS
from pma_gym.rollout import Trajectory
from pma_gym.scenarios import THESIS_SCENARIOS, Scenario

DEFAULT_OUT = "out/reproduction"  # ignored by git; the committed docs/reproduction is an explicit --out
MARKER = "report.md"  # every complete output holds it (an existing folder without it is not replaced)
#: what else reproduce writes (replaced as a whole; other files in --out are kept)
OWNED = ("exp_*.png", "fig_*.png", "metrics.csv", "claims.csv", "openloop.csv", "physical")
DPI_RANGE = (50, 600)  # PNG resolution: 600 dpi is print quality, more only costs memory
HOLD = 0.1  # s, how long the error must stay inside the band to count as settled


@dataclass(frozen=True)
class Experiment:
    """One thesis experiment: its runs (scenario keys) and the figure it reproduces."""

    number: int
    figure: str
    runs: tuple[str, ...]
    needs: tuple[str, ...] = ()  # extra runs its claims compare against

    @property
    def name(self) -> str:
        return f"thesis-{self.number}"


def _experiments() -> list[Experiment]:
    out = [Experiment(1, "5.2", ("thesis-1-0.5kg", "thesis-1-1.0kg", "thesis-1-1.5kg"))]
    needs = {3: ("thesis-2",), 4: ("thesis-2",), 8: ("nominal-8",), 9: ("nominal-8",),
             10: ("nominal-10",), 11: ("nominal-8",), 13: ("thesis-12",), 14: ("thesis-12",),
             15: ("thesis-12",)}
    for n in range(2, 16):
        scen = THESIS_SCENARIOS[f"thesis-{n}"]
        fig = scen.description.split()[1] if scen.description.startswith("Fig.") else ""
        out.append(Experiment(n, fig, (f"thesis-{n}",), needs.get(n, ())))
    return out


EXPERIMENTS: tuple[Experiment, ...] = tuple(_experiments())


def run_scenarios() -> dict[str, Scenario]:
    """Every scenario the reproduction may run, by key: the thesis ones and the comparison runs."""
    out: dict[str, Scenario] = dict(THESIS_SCENARIOS)
    for key, base in (("nominal-8", "thesis-8"), ("nominal-10", "thesis-10")):
        s = THESIS_SCENARIOS[base]
        out[key] = dataclasses.replace(s, name=key, schedule=(), description=f"{base} without steps")
    return out


def select(only: Sequence[str] | None) -> list[Experiment]:
    """Experiments named by ``--only`` (``thesis-6``, ``6``, ``thesis-1-0.5kg``); all if None."""
    if not only:
        return list(EXPERIMENTS)
    chosen = []
    for item in only:
        key = item if item.startswith("thesis-") else f"thesis-{item}"
        hits = [e for e in EXPERIMENTS if e.name == key or key in e.runs]
        if not hits:
            valid = [e.name for e in EXPERIMENTS] + list(EXPERIMENTS[0].runs)
            raise ValueError(f"--only {item!r} names no thesis experiment; valid are {valid}")
        for e in hits:
            if e not in chosen:
                chosen.append(e)
    return sorted(chosen, key=lambda e: e.number)


def simulate(key: str, valve: str = "thesis") -> Trajectory:
    """One closed-loop run of the oracle flatness controller (module-level: picklable)."""
    from baselines.flatness import FlatnessController

    scen = run_scenarios()[key]
    env = PLANTS[scen.plant].env_class()(scenario=scen, valve=valve)
    from pma_gym.rollout import rollout

    return rollout(env, FlatnessController(plant=scen.plant, valve=valve))


def simulate_all(keys: Sequence[str], valve: str, jobs: int, progress: bool = True) -> dict[str, Trajectory]:
    """Run ``keys`` (in ``jobs`` processes when > 1) with a tqdm progress bar."""
    from tqdm import tqdm

    bar = tqdm(total=len(keys), desc="thesis runs", unit="run", disable=not progress, file=sys.stderr)
    out: dict[str, Trajectory] = {}
    with bar:  # closed before an interruption's message is printed
        if jobs <= 1 or len(keys) <= 1:
            for k in keys:
                bar.set_postfix_str(k)
                out[k] = simulate(k, valve)
                bar.update()
        else:
            from concurrent.futures import as_completed

            from pma_gym.output import worker_pool

            with worker_pool(jobs) as pool:
                futures = {pool.submit(simulate, k, valve): k for k in keys}
                for f in as_completed(futures):
                    out[futures[f]] = f.result()
                    bar.set_postfix_str(futures[f])
                    bar.update()
    return {k: out[k] for k in keys}


# ------------------------------------------------------------------ claims (docs/model.md section 3)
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


COMPARISON_STEPS = (3.0, 6.0)
#: z(0.25 s) of the 1 kg open-loop step on an independent model; holds within 0.2 mm
OPENLOOP_REFERENCE = {"viscous": 0.0594, "karnopp": 0.0649}


def summaries(trajs: dict[str, Trajectory]) -> dict[str, dict]:
    """``summarize`` of every run at its plant's band; exp 4 also at 1e-6 m (key ``thesis-4:fine``)."""
    scen = run_scenarios()
    out = {}
    for k, tr in trajs.items():
        # the runs without steps are measured at their base run's step times, to compare segments
        steps = COMPARISON_STEPS if k.startswith("nominal-") else None
        out[k] = summarize(tr, band=PLANTS[scen[k].plant].settling_band, hold=HOLD, step_times=steps)
        out[k].update(p_min_bar=float(tr.p.min()) / 1e5, p_max_bar=float(tr.p.max()) / 1e5,
                      end_time=float(tr.t[-1]), termination_reason=tr.termination_reason or "")
    if "thesis-4" in trajs:
        out["thesis-4:fine"] = summarize(trajs["thesis-4"], band=1e-6, hold=HOLD)
    return out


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


# ------------------------------------------------------------------ figures
def plot_experiment(exp: Experiment, trajs: dict[str, Trajectory], path: Path, dpi: int = 90) -> None:
    """The thesis' four panels: U; output and desired output; error; pressure."""
    import matplotlib.pyplot as plt

    scen = run_scenarios()
    plant = scen[exp.runs[0]].plant
    kind = PLANTS[plant]
    k, unit, out_name = kind.plot_scale, kind.plot_unit, kind.output_name
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.5), sharex=True)
    for key in exp.runs:
        tr = trajs[key]
        label = f"ms = {scen[key].params['ms']:g} kg" if len(exp.runs) > 1 else None
        (line,) = axes[0].plot(tr.t, tr.u, lw=0.8, label=label)
        c = line.get_color()
        axes[1].plot(tr.t, tr.y * k, color=c, lw=1.0, label="actual" if label is None else label)
        axes[2].plot(tr.t, tr.error * k, color=c, lw=0.8)
        axes[3].plot(tr.t, tr.p / 1e5, color=c, lw=1.0)
    tr = trajs[exp.runs[0]]
    axes[1].plot(tr.t, tr.y_ref * k, "k--", lw=0.8, label="desired")
    for ax in axes:
        for ts in tr.step_times:
            ax.axvline(ts, color="grey", ls=":", lw=0.8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("U [V]")
    axes[1].set_ylabel(f"{out_name} [{unit}]")
    axes[2].set_ylabel(f"error y - y_d [{unit}]")
    axes[3].set_ylabel("pressure [bar]")
    axes[3].set_xlabel("t [s]")
    axes[1].legend(fontsize=8, loc="best")
    s = scen[exp.runs[0]]
    steps = ", ".join(f"{n} -> {v:g} at {p.t:g} s" for p in s.schedule for n, v in p.changes.items())
    axes[0].set_title(f"Experiment {exp.number} (thesis Fig. {exp.figure}): {plant}, {s.friction} friction"
                      + (f"\n{steps}" if steps else ""), fontsize=9)
    if exp.number == 1:  # as Fig. 5.2: zoom the error panel on the error after the approach
        late = max(float(np.max(np.abs(trajs[r].error[trajs[r].t >= 1.0]))) for r in exp.runs)
        axes[2].set_ylim(-1.5 * late * k, 1.5 * late * k)
        axes[2].set_ylabel(f"error y - y_d [{unit}]\n(zoomed; start off scale)")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


# ------------------------------------------------------------------ report
REPORT_KEYS = ("onset_time", "peak_error_1", "recovery_time_1", "peak_error_2", "recovery_time_2",
               "settled_max_error", "rms_error", "rms_error_after_onset", "max_abs_u", "rms_u",
               "total_variation_u", "stick_fraction", "p_min_bar", "p_max_bar", "terminated")


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        return f"{v:.3g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"
    return str(v)


def write_report(path: Path, command: str, experiments: Sequence[Experiment], summ: dict,
                 claims: list[dict], openloop_rows: list[dict] | None, wall: float, valve: str) -> None:
    scen = run_scenarios()
    held = sum(c["holds"] for c in claims)
    lines = [
        "# Reproduction of the thesis experiments",
        "",
        "Generated by",
        "",
        "```",
        command,
        "```",
        "",
        f"Valve: `{valve}`. Controller: `FlatnessController(knowledge=\"oracle\", acceleration=\"measured\", "
        "poles=(-25, -25, -25))`, the thesis' own set-up (docs/model.md section 2). Plant: RK4, 1 ms, "
        "Karnopp or viscous friction as each experiment prescribes (docs/model.md section 3). "
        f"Wall time of the closed-loop runs: {wall:.1f} s.",
        "",
        "Metric definitions: `pma_gym/metrics.py`. The settling band is 1e-4 m (length) and 0.01 rad "
        f"(joint); the error counts as settled once it stays inside the band for {HOLD:g} s. *Onset* "
        "is the first such time; *peak k* is the largest error after the k-th parameter step (3 s, 6 s) "
        "and *recovery k* the time from the step until the error is settled again; *settled max* is the "
        "largest error after onset outside the disturbance intervals. Errors are y - y_d in m or rad.",
        "",
        "Each thesis claim (docs/model.md section 3) is checked with an explicit tolerance "
        "(`CLAIMS` in `pma_gym/apps/reproduce.py`): the thesis figures are read off plots, so a stated "
        "value (an error or a time) holds when the measured one is within a factor 1.5 of it, an "
        "order-of-magnitude value (\"~1e-5 m\") within a factor 3; qualitative claims are checked as "
        "the comparison they state. With the thesis valve a note follows a claim that does not hold.",
        "",
        f"## Claims: {held} of {len(claims)} hold",
        "",
        "| exp | thesis claim | measured | holds |",
        "|---|---|---|---|",
    ]
    for c in claims:
        holds = "yes" if c["holds"] else "**no**"
        if not c["holds"] and c.get("note"):
            holds += f" ({c['note']})"
        cells = [str(c["experiment"]), c["claim"], c["measured"], holds]
        lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
    lines += ["", "## Measured figures per run", "",
              "| run | " + " | ".join(REPORT_KEYS) + " |",
              "|---|" + "---|" * len(REPORT_KEYS)]
    for e in experiments:
        for k in e.runs:
            cells = " | ".join(_fmt(summ[k].get(key, math.nan)) for key in REPORT_KEYS)
            lines.append(f"| {k} | {cells} |")
    ended = [f"{k} ({summ[k]['termination_reason']} at t = {summ[k]['end_time']:.2f} s)"
             for e in experiments for k in e.runs if summ[k]["terminated"]]
    if ended:
        lines += ["", "Runs that left the working range (the env terminates them; their metrics cover the "
                  "part before): " + ", ".join(ended) + "."]
        if valve == "physical":
            lines += ["", "The physical valve keeps the pressure within [p0, ps] (docs/model.md 4); "
                      "where a run needs "
                      "less than ambient pressure (the thesis valve's joint runs reach about 0.85 bar, "
                      "docs/model.md 1.6), no voltage can deliver it."]
    lines += ["", "## Figures", ""]
    for e in experiments:
        s = scen[e.runs[0]]
        lines += [f"### Experiment {e.number} (thesis Fig. {e.figure}): {s.plant}, {s.friction}", "",
                  f"![experiment {e.number}](exp_{e.number}.png)", ""]
    if openloop_rows is not None:
        lines += [
            "## Model validation: open-loop and static figures (thesis section 4.4)", "",
            "Step U = 0 -> 0.02 V at t = 0 and impulses ending at 0.25 s (Fig. 4.11) or 0.35 s "
            "(Fig. 4.13, 4.15), from rest at 0.065 m with the equilibrium pressure. The open loop is "
            "unstable (docs/model.md 1.6): each run ends when the length reaches z_min = 52 mm. "
            "An independent "
            "model gives, for 1 kg, z(0.25 s) = 0.0594 m (viscous) and 0.0649 m (Karnopp).",
            "",
            "| figure | run | z at 0.25 s [m] | p at 0.25 s [bar] | reached z_min at [s] |",
            "|---|---|---|---|---|",
        ]
        for r in openloop_rows:
            end = f"{r['t_end']:.3f}" if r["reached_z_min"] else "not reached"
            lines.append(f"| {r['figure']} | {r['label']} | {r['z_at_0_25']:.4f} | "
                         f"{r['p_at_0_25_bar']:.3f} | {end} |")
        if valve == "thesis":  # the independent values are for the thesis valve
            lines += ["", "| check (independent model) | expected | measured | holds |",
                      "|---|---|---|---|"]
        for r in openloop_rows:
            if r["figure"] == "4.10" and valve == "thesis":
                want = OPENLOOP_REFERENCE[r["friction"]]
                ok = abs(r["z_at_0_25"] - want) <= 2e-4
                lines.append(f"| 1 kg {r['friction']} step: z at 0.25 s | {want:.4f} m | "
                             f"{r['z_at_0_25']:.4f} m | {'yes' if ok else '**no**'} |")
        lines.append("")
        for fid in ("4.3", "4.7", "4.9", "4.10", "4.11", "4.12", "4.13", "4.14", "4.15"):
            lines += [f"![Fig. {fid}](fig_{fid.replace('.', '_')}.png)", ""]
    path.write_text("\n".join(lines))


# ------------------------------------------------------------------ command
def _check(valve: str, jobs: int, dpi: int) -> None:
    if valve not in ("thesis", "physical"):
        raise ValueError(f"valve = {valve!r}; valid valves are ['physical', 'thesis']")
    if not (isinstance(jobs, int) and jobs >= 0):
        raise ValueError(f"jobs = {jobs!r} must be an integer >= 0 (0: one per CPU)")
    if not (isinstance(dpi, int) and DPI_RANGE[0] <= dpi <= DPI_RANGE[1]):
        raise ValueError(f"dpi = {dpi!r} is not allowed; it must be an integer in {list(DPI_RANGE)}")


def reproduce(only: Sequence[str] | None = None, out: str | Path = DEFAULT_OUT, valve: str = "thesis",
              jobs: int = 1, openloop: bool | None = None, dpi: int = 90, progress: bool = True,
              command: str | None = None) -> dict[str, Any]:
    """Run the selected experiments and write figures, report and CSV into ``out``.

    ``out`` is replaced as a whole once everything is written (``pma_gym.output``): an
    interrupted run leaves the previous folder as it was. Returns ``{"trajectories",
    "summaries", "claims", "files", "wall_time"}``.
    """
    from pma_gym.output import atomic_output_dir

    _check(valve, jobs, dpi)
    experiments = select(only)
    final = Path(out)
    cmd = command or "pma-gym reproduce " + " ".join(
        ([f"--only {' '.join(only)}"] if only else []) + [f"--out {final}", f"--valve {valve}"])
    with atomic_output_dir(final, MARKER, OWNED) as tmp:
        res = write_reproduction(tmp, experiments, valve, jobs, openloop, dpi, progress, cmd, bool(only))
    res["files"] = [final / f.relative_to(tmp) for f in res["files"]]
    return res


def write_reproduction(out: Path, experiments: Sequence[Experiment], valve: str, jobs: int,
                       openloop: bool | None, dpi: int, progress: bool, command: str,
                       partial: bool = False) -> dict[str, Any]:
    """``reproduce`` into the existing folder ``out`` (no atomic rename: the caller's job)."""
    import matplotlib

    matplotlib.use("Agg")
    if openloop is None:
        openloop = not partial
    keys: list[str] = []
    for e in experiments:
        keys += [k for k in (*e.runs, *e.needs) if k not in keys]
    out.mkdir(parents=True, exist_ok=True)
    jobs = jobs or (os.cpu_count() or 1)
    t0 = time.perf_counter()
    trajs = simulate_all(keys, valve, jobs, progress)
    wall = time.perf_counter() - t0
    summ = summaries(trajs)
    claims = evaluate_claims(experiments, trajs, summ, notes=valve == "thesis")
    files = []
    for e in experiments:
        path = out / f"exp_{e.number}.png"
        plot_experiment(e, trajs, path, dpi)
        files.append(path)
    ol_rows = None
    if openloop:
        from pma_gym.apps import openloop as ol

        ol_trajs = {r: ol.simulate(r, valve) for r in ol.OPENLOOP_RUNS}
        ol_rows = ol.openloop_table(ol_trajs)
        files += ol.plot_openloop(ol_trajs, out, dpi) + ol.plot_static(out, dpi)
        write_csv(out / "openloop.csv", ol_rows)
    scen = run_scenarios()
    rows = []
    for k, s in summ.items():
        base = k.split(":")[0]
        rows.append(dict(run=k, plant=scen[base].plant, friction=scen[base].friction, **s))
    write_csv(out / "metrics.csv", rows)
    write_csv(out / "claims.csv", claims)
    write_report(out / MARKER, command, experiments, summ, claims, ol_rows, wall, valve)
    files += [out / "metrics.csv", out / "claims.csv", out / MARKER]
    return dict(trajectories=trajs, summaries=summ, claims=claims, files=files, wall_time=wall)


COMPARE_KEYS = ("peak_error_1", "peak_error_2", "rms_error_after_onset", "max_abs_u")


def valve_comparison(thesis: dict[str, Any], physical: dict[str, Any]) -> list[str]:
    """Markdown lines: every run's figures with the thesis valve beside the physical one."""
    held = [sum(c["holds"] for c in r["claims"]) for r in (thesis, physical)]
    lines = ["", "## Thesis valve vs physical valve", "",
             "The same runs with the physical valve (docs/model.md section 4: charging from the supply, "
             "exhausting "
             "to ambient, choked flow), which the flatness controller inverts in place of the thesis "
             f"valve. Thesis claims holding: {held[0]} of {len(thesis['claims'])} (thesis valve), "
             f"{held[1]} of {len(physical['claims'])} (physical valve); the physical valve's own report "
             "and figures are in [physical/](physical/report.md). Each cell: thesis / physical.", "",
             "| run | " + " | ".join(COMPARE_KEYS) + " | ends (physical) |",
             "|---|" + "---|" * (len(COMPARE_KEYS) + 1)]
    for k, a in thesis["summaries"].items():
        b = physical["summaries"][k]
        cells = [f"{_fmt(a.get(key, math.nan))} / {_fmt(b.get(key, math.nan))}" for key in COMPARE_KEYS]
        end = f"{b['termination_reason']} at {b['end_time']:.2f} s" if b["terminated"] else "full 9 s"
        lines.append(f"| {k} | " + " | ".join(cells) + f" | {end} |")
    return lines


def _command(args: argparse.Namespace, valve: str, out: str) -> str:
    words = [*(["--only", *args.only] if args.only else []), "--out", out, "--valve", valve]
    return shlex.join(["pma-gym", "reproduce", *words] + (["--no-openloop"] if args.no_openloop else []))


def _handle(args: argparse.Namespace) -> int:
    from pma_gym.output import atomic_output_dir, plural

    valves = ("thesis", "physical") if args.valve == "both" else (args.valve,)
    for valve in valves:
        _check(valve, args.jobs, args.dpi)
    experiments = select(args.only)
    command = _command(args, args.valve, args.out)
    results, lines = {}, []
    with atomic_output_dir(args.out, MARKER, OWNED) as tmp:
        for valve in valves:
            out = tmp if valve == valves[0] else tmp / "physical"
            final = Path(args.out) if valve == valves[0] else Path(args.out) / "physical"
            openloop = False if args.no_openloop or valve != valves[0] else None
            results[valve] = res = write_reproduction(out, experiments, valve, args.jobs, openloop, args.dpi,
                                                      not args.quiet, command, bool(args.only))
            held = sum(c["holds"] for c in res["claims"])
            runs = plural(len(res["trajectories"]), "run")
            lines.append(f"{valve} valve: {runs} in {res['wall_time']:.1f} s; "
                         f"{held}/{len(res['claims'])} thesis claims hold; report: {final / MARKER}")
        if args.valve == "both":
            report = tmp / MARKER
            text = report.read_text().split("\n## Figures\n", 1)
            side = "\n".join(valve_comparison(results["thesis"], results["physical"]))
            report.write_text(text[0].rstrip("\n") + "\n" + side + "\n\n## Figures\n" + text[1])
    print("\n".join(lines))
    return 0


def register(subparsers: Any) -> None:
    """Add the ``reproduce`` subcommand to the ``pma-gym`` parser."""
    p = subparsers.add_parser(
        "reproduce", help="run the thesis experiments and write figures and a report",
        description="Run the thesis experiments (section 5.4) with the oracle flatness controller and "
                    "write figures, a Markdown report and CSV; also the chapter-4 open-loop figures.")
    p.add_argument("--only", nargs="+", metavar="EXP",
                   help="experiments to run, e.g. thesis-6 or 6 (thesis-1 runs its three masses); "
                        "with --only the open-loop figures are skipped")
    p.add_argument("--out", default=DEFAULT_OUT,
                   help=f"output folder, replaced as a whole when the run completes (default {DEFAULT_OUT}; "
                        "the committed report is --out docs/reproduction --valve both)")
    p.add_argument("--valve", default="thesis", choices=("thesis", "physical", "both"),
                   help="valve model; both: the thesis valve in OUT, the physical one in OUT/physical "
                        "and a side-by-side table in OUT/report.md")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (0: one per CPU; default 1)")
    p.add_argument("--no-openloop", action="store_true", help="skip the chapter-4 open-loop figures")
    p.add_argument("--dpi", type=int, default=90,
                   help=f"PNG resolution, {DPI_RANGE[0]} to {DPI_RANGE[1]} (default 90)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_handle)
