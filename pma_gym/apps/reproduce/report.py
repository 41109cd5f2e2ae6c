"""The reproduction's output folder: the figures, ``metrics.csv``, ``claims.csv`` and ``report.md``."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pma_gym.apps.reproduce.claims import evaluate_claims
from pma_gym.apps.reproduce.experiments import HOLD, Experiment, run_scenarios, simulate_all, summaries
from pma_gym.apps.tables import write_csv
from pma_gym.plants import PLANTS
from pma_gym.rollout import Trajectory

MARKER = "report.md"  # every complete output holds it (an existing folder without it is not replaced)
#: z(0.25 s) of the 1 kg open-loop step on an independent model; holds within 0.2 mm
OPENLOOP_REFERENCE = {"viscous": 0.0594, "karnopp": 0.0649}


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
    """``report.md``: how it was made, the claims, the measured figures, the figures and (unless
    ``openloop_rows`` is None) the open-loop checks."""
    lines = (_preamble(command, claims, wall, valve) + _claims_table(claims)
             + _runs_table(experiments, summ, valve) + _figure_links(experiments))
    if openloop_rows is not None:
        lines += _openloop_section(openloop_rows, valve)
    path.write_text("\n".join(lines))


def _preamble(command: str, claims: list[dict], wall: float, valve: str) -> list[str]:
    held = sum(c["holds"] for c in claims)
    return [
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
        "(`CLAIMS` in `pma_gym/apps/reproduce/claims.py`): the thesis figures are read off plots, "
        "so a stated value (an error or a time) holds when the measured one is within a factor 1.5 of it, an "
        "order-of-magnitude value (\"~1e-5 m\") within a factor 3; qualitative claims are checked as "
        "the comparison they state. With the thesis valve a note follows a claim that does not hold.",
        "",
        f"## Claims: {held} of {len(claims)} hold",
        "",
        "| exp | thesis claim | measured | holds |",
        "|---|---|---|---|",
    ]


def _claims_table(claims: list[dict]) -> list[str]:
    lines: list[str] = []
    for c in claims:
        holds = "yes" if c["holds"] else "**no**"
        if not c["holds"] and c.get("note"):
            holds += f" ({c['note']})"
        cells = [str(c["experiment"]), c["claim"], c["measured"], holds]
        lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
    return lines


def _runs_table(experiments: Sequence[Experiment], summ: dict, valve: str) -> list[str]:
    lines = ["", "## Measured figures per run", "",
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
    return lines


def _figure_links(experiments: Sequence[Experiment]) -> list[str]:
    scen = run_scenarios()
    lines = ["", "## Figures", ""]
    for e in experiments:
        s = scen[e.runs[0]]
        lines += [f"### Experiment {e.number} (thesis Fig. {e.figure}): {s.plant}, {s.friction}", "",
                  f"![experiment {e.number}](exp_{e.number}.png)", ""]
    return lines


def _openloop_section(openloop_rows: list[dict], valve: str) -> list[str]:
    lines = [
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
    return lines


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
