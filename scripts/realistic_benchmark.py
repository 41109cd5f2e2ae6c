"""The "realistic" group: the thesis scenarios and the physical law's, on a rig with realistic
sensors (noise, offset, ADC, 2 ms delay, no velocity sensor) and valve dynamics (100 Hz lag,
3 ms dead time, 0.1 V deadband), for the controllers that a rig can run.

Rows per scenario: the flatness controller (oracle and nominal parameters) and PID fed by an
observer from the readings, agents trained on the same rig (``--agent DIR``, thesis joint
scenarios only: they were trained there), and, as the bound the rig takes away, the oracle
flatness controller with exact state feedback and ideal parts. Writes a Markdown table, a CSV
and a bar chart.

    python scripts/realistic_benchmark.py --out docs/realistic --agent results/rig-agent/joint-ppo-realistic
    python scripts/realistic_benchmark.py --out out/realistic --quick    # 4 scenarios
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from baselines import PID, FlatnessController
from baselines.rig import RigFlatnessController
from pma_gym import metrics
from pma_gym.apps.tables import write_csv
from pma_gym.model.sensors import quantize
from pma_gym.plants import plant_kind
from pma_gym.rollout import rollout
from pma_gym.scenarios import SCENARIOS
from pma_gym.scenarios.benchmark import nominal_params

RIG = {"sensors": "realistic", "valve_dynamics": "realistic"}
RMS_FROM = 0.5  # s, as the main benchmark
THESIS = [f"thesis-{k}" for k in range(2, 16)]
PHYSICAL = ["physical-length", "physical-joint"]
OBSERVER = "eso"
EXACT = "flatness-oracle, exact state (ideal rig)"
ONLY_RIG = (EXACT, "rig-ready flatness-nominal (ekf)")  # the --rig rows


def policies(plant: str, scenario) -> dict[str, tuple]:
    """name -> (controller, env settings)."""
    nominal = nominal_params(scenario) if scenario.force_law == "thesis" else None
    law = scenario.force_law
    out = {
        EXACT: (FlatnessController(plant=plant), {}),
        "flatness-oracle + observer": (FlatnessController(plant=plant, observer=OBSERVER), RIG),
        # the PID's own nominal parameters on the thesis geometry (as in the main benchmark), the
        # scenario's on the physical law's joint geometry, which they cannot guess
        "pid + observer": (PID(plant=plant, observer=OBSERVER,
                               params=None if law == "thesis" else scenario.initial_params()), RIG),
    }
    if nominal is not None:
        out["flatness-nominal + observer"] = (
            FlatnessController(plant=plant, knowledge="nominal", params=nominal, observer=OBSERVER), RIG)
        out["rig-ready flatness-nominal (ekf)"] = (
            RigFlatnessController(plant=plant, knowledge="nominal", params=nominal), RIG)
    out["rig-ready flatness-oracle (ekf)"] = (RigFlatnessController(plant=plant), RIG)
    return {name: (ctrl, dict(kw, force_law=law)) for name, (ctrl, kw) in out.items()}


def run(names: list[str], agents: list[str], only: list[str] | None = None) -> list[dict]:
    from pathlib import Path as _Path

    loaded = []
    for folder in agents:
        from train.agent import AgentPolicy  # the train extra; only when an agent is asked for

        loaded.append((_Path(folder).name, AgentPolicy(folder)))
    rows = []
    tasks = [(name, SCENARIOS[name]) for name in names]
    for name, scenario in tqdm(tasks, desc="scenarios", file=sys.stderr):
        kind = plant_kind(scenario.plant)
        cls = kind.env_class()
        pols = policies(scenario.plant, scenario)
        pols = {k: v for k, v in pols.items() if only is None or k in only}
        if scenario.force_law == "thesis":  # the agents run on the plant and law they were trained on
            pols.update({f"agent {label}": (agent, dict(RIG)) for label, agent in loaded
                         if agent.env_id == kind.env_id})
        for policy, (ctrl, kw) in pols.items():
            env = cls(scenario=scenario, **kw)
            t0 = time.perf_counter()
            traj = rollout(env, ctrl, seed=0)
            late = traj.error[traj.t >= RMS_FROM]
            rows.append({
                "scenario": name, "plant": scenario.plant, "force_law": scenario.force_law, "policy": policy,
                "rms_error_from_0.5s": metrics.rms(late) if not traj.terminated else math.nan,
                "terminated": traj.terminated, "termination_reason": traj.termination_reason or "",
                "end_time": float(traj.t[-1]), "total_variation_u": float(np.abs(np.diff(traj.u)).sum()),
                "wall_s": round(time.perf_counter() - t0, 3),
                # the encoder step's own error along the run: the floor no state estimate beats
                "encoder_floor": metrics.rms(quantize(traj.y, plant_kind(scenario.plant).output_sensor[0])[
                    traj.t >= RMS_FROM] - traj.y[traj.t >= RMS_FROM]),
            })
    return rows


def markdown(rows: list[dict], command: str) -> str:
    pols = list(dict.fromkeys(r["policy"] for r in rows))
    lines = [
        "# The realistic group: controllers a rig can run", "",
        f"Made by `{command}`.", "",
        "Rig: realistic sensors (pressure: noise 3 kPa, offset 15 kPa, 12 bit ADC; length: 12 bit over "
        "100 mm with half a step of noise, or a 12 bit angle encoder; 2 samples of delay; no velocity "
        "sensor) and valve dynamics (100 Hz first-order lag, 3 ms dead time, 0.1 V deadband). The "
        f"controllers read only the measured pressure and output; an observer (`{OBSERVER}`) estimates "
        "z' and z''. The first column is the oracle flatness controller on the ideal rig, for comparison.",
        "", "RMS tracking error for t >= 0.5 s (m for the length plant, rad for the joint); "
        "`ended at t s` where the run left the working range.", "",
        "| scenario | " + " | ".join(pols) + " |", "|---|" + "---|" * len(pols),
    ]
    for sc in dict.fromkeys(r["scenario"] for r in rows):
        cells = []
        for pol in pols:
            r = next((r for r in rows if r["scenario"] == sc and r["policy"] == pol), None)
            if r is None:
                cells.append("-")
            elif r["terminated"]:
                cells.append(f"ended at {r['end_time']:.2f} s ({r['termination_reason']})")
            else:
                cells.append(f"{r['rms_error_from_0.5s']:.3g}")
        lines.append(f"| {sc} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def rig_ratios(rows: list[dict]) -> str:
    """The rig-ready controller's RMS against the exact-state oracle's, beside the encoder's floor."""
    lines = ["", "| scenario | exact state, mrad | rig-ready nominal, mrad | ratio "
             "| encoder step floor, mrad |", "|---|---|---|---|---|"]
    for sc in dict.fromkeys(r["scenario"] for r in rows):
        ex, rg = (next(r for r in rows if r["scenario"] == sc and r["policy"] == p) for p in ONLY_RIG)
        e_ex, e_rg = ex["rms_error_from_0.5s"], rg["rms_error_from_0.5s"]
        cell = (f"ended at {rg['end_time']:.2f} s | -" if rg["terminated"]
                else f"{e_rg * 1e3:.2f} | {e_rg / e_ex:.2f}")
        lines.append(f"| {sc} | {e_ex * 1e3:.2f} | {cell} | {ex['encoder_floor'] * 1e3:.2f} |")
    return "\n".join(lines) + "\n"


def plot(path: Path, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plants = [p for p in ("length", "joint") if any(r["plant"] == p for r in rows)]
    fig, axes = plt.subplots(len(plants), 1, figsize=(10, 3.6 * len(plants)), squeeze=False)
    pols = list(dict.fromkeys(r["policy"] for r in rows))
    for ax, plant in zip(axes[:, 0], plants, strict=True):
        scs = list(dict.fromkeys(r["scenario"] for r in rows if r["plant"] == plant))
        w = 0.8 / len(pols)
        for j, pol in enumerate(pols):
            vals = []
            for sc in scs:
                r = next((r for r in rows if r["scenario"] == sc and r["policy"] == pol), None)
                vals.append(np.nan if r is None or r["terminated"] else r["rms_error_from_0.5s"])
            ax.bar(np.arange(len(scs)) + (j - (len(pols) - 1) / 2) * w, vals, w, label=pol)
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(scs)), scs, rotation=30, ha="right")
        ax.set_ylabel(f"RMS error, t >= 0.5 s [{'m' if plant == 'length' else 'rad'}]")
        ax.set_title(f"{plant} plant (missing bar: the run left the working range)")
    axes[-1, 0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.35), ncol=2, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/realistic", help="output folder (default: out/realistic)")
    ap.add_argument("--quick", action="store_true", help="4 scenarios only")
    ap.add_argument("--rig", action="store_true",
                    help="thesis-6 ... thesis-15 only: exact-state oracle and rig-ready nominal flatness")
    ap.add_argument("--agent", nargs="+", action="extend", default=[], metavar="DIR",
                    help="agent folders trained on this rig (`pma-gym train ... --hp env_kwargs=...`); "
                         "only folders you made or trust")
    args = ap.parse_args(argv)
    names = ["thesis-3", "thesis-7", *PHYSICAL] if args.quick else THESIS + PHYSICAL
    only = None
    if args.rig:
        names, only = THESIS[4:], list(ONLY_RIG)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = run(names, args.agent, only)
    flags = (" --quick" if args.quick else "") + (" --rig" if args.rig else "")
    command = "python scripts/realistic_benchmark.py" + (f" --out {args.out}" if args.out else "") + flags + (
        "".join(f" --agent {a}" for a in args.agent))
    write_csv(out / "runs.csv", rows)
    (out / "README.md").write_text(markdown(rows, command) + (rig_ratios(rows) if args.rig else ""))
    plot(out / "rms_realistic.png", rows)
    print(f"wrote {out / 'README.md'}, runs.csv and rms_realistic.png ({len(rows)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
