"""Robustness of the rig-ready controllers: the thesis joint scenarios on the nominal realistic rig
and on rigs off by a stated amount, the controllers believing the nominal rig throughout.

Rigs (``RIGS``; each from ``Sensors.realistic`` and ``Actuator.realistic`` with one figure changed):

* ``nominal``: the realistic rig (2 samples of sensing delay, 100 Hz valve, 3 kPa pressure
  noise, 15 kPa pressure offset, 3 ms dead time, 0.1 V deadband);
* ``delay+1``: one more sample of sensing delay (3 samples);
* ``valve-50Hz``: the valve's lag at 50 Hz instead of 100 Hz;
* ``noise-x2``: twice the noise's standard deviations (pressure 6 kPa; the joint's angle encoder
  has no noise beyond its ADC step, so twice it is still none);
* ``offset+30kPa``: the pressure reading's offset 30 kPa above the nominal (45 kPa).

Controllers: the rig-ready flatness controller with nominal knowledge
(``baselines.rig``), the rig PID (``baselines.rig_pid``, the gains of ``--pid``), today's
nominal flatness controller fed by the extended-state observer, and the agent trained on the
nominal rig (``--agent``); on request (``--controllers``) also the rig PID with the PID's own gains,
the tuning's starting point. Each is reset on a twin env with the nominal rig (what it is told of
the rig: delays, lag, deadband, noise and offset) and then run on the perturbed one.

Writes ``OUT.csv`` (one row per run; ``--resume`` keeps the rows there and runs the rest) and
``OUT.md``:

    python scripts/rig_robustness.py --out docs/realistic/robustness --pid results/sweeps/rig-pid-1ms-tuned \\
        --agent results/rig-agent/joint-ppo-realistic
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from baselines import FlatnessController
from baselines.pid import DEFAULT_GAINS
from baselines.rig import RigFlatnessController
from baselines.rig_pid import RigPID
from pma_gym import metrics
from pma_gym.envs import PMAJointEnv
from pma_gym.model.actuator import Actuator
from pma_gym.model.sensors import Sensors
from pma_gym.rollout import rollout
from pma_gym.scenarios import SCENARIOS, nominal_params

SCENARIO_NAMES = [f"thesis-{k}" for k in range(6, 16)]
RMS_FROM = 0.5  # s, as the benchmarks
DT = 1e-3
#: the perturbations' amounts (module docstring)
EXTRA_DELAY, SLOW_VALVE_HZ, NOISE_FACTOR, OFFSET_SHIFT = 1, 50.0, 2.0, 30e3


def rig(name: str, plant: str = "joint", dt: float = DT) -> tuple[Sensors, Actuator]:
    """The sensors and valve of the rig ``name`` (``RIGS``)."""
    sensors, valve = Sensors.realistic(plant), Actuator.realistic(dt)
    if name == "delay+1":
        sensors = dataclasses.replace(sensors, delay=sensors.delay + EXTRA_DELAY)
    elif name == "valve-50Hz":
        valve = Actuator(SLOW_VALVE_HZ, valve.delay, valve.deadband, dt)
    elif name == "noise-x2":
        sensors = dataclasses.replace(sensors, pressure_noise=NOISE_FACTOR * sensors.pressure_noise,
                                      length_noise=NOISE_FACTOR * sensors.length_noise)
    elif name == "offset+30kPa":
        sensors = dataclasses.replace(sensors, pressure_offset=sensors.pressure_offset + OFFSET_SHIFT)
    elif name != "nominal":
        raise ValueError(f"rig = {name!r} is not allowed; valid names are {list(RIGS)}")
    return sensors, valve


RIGS = ("nominal", "delay+1", "valve-50Hz", "noise-x2", "offset+30kPa")
UNTUNED = "rig PID, the PID's gains"


class Believing:
    """``policy`` reset on ``told`` (an env with the rig it is told of, reset as the run's env is:
    the env's plant settings are set at reset) whatever env it runs on."""

    def __init__(self, policy: Any, told: Any, seed: int = 0) -> None:
        self.policy, self.told, self.seed = policy, told, seed

    def reset(self, env: Any = None) -> None:
        self.told.reset(seed=self.seed)
        self.policy.reset(self.told)

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return self.policy.act(obs, info)


def controllers(pid_gains: Any, agent: str | None) -> dict[str, Callable[[Any], Any]]:
    """name -> a fresh controller for a scenario."""
    out: dict[str, Callable[[Any], Any]] = {
        "rig-ready flatness-nominal": lambda sc: RigFlatnessController(
            plant="joint", knowledge="nominal", params=nominal_params(sc)),
        "rig PID": lambda sc: RigPID(plant="joint", gains=pid_gains, params=nominal_params(sc)),
        # the sweep's starting point, for comparison (not run by default)
        UNTUNED: lambda sc: RigPID(plant="joint", gains=DEFAULT_GAINS["joint"], params=nominal_params(sc)),
        "flatness-nominal + eso": lambda sc: FlatnessController(
            plant="joint", knowledge="nominal", params=nominal_params(sc), observer="eso"),
    }
    if agent:
        from train.agent import AgentPolicy  # the train extra; only when an agent is asked for

        policy = AgentPolicy(agent)
        out[f"agent {Path(agent).name}"] = lambda sc: policy
    return out


def run_one(scenario: str, rig_name: str, make: Callable[[Any], Any]) -> dict:
    """One run: the controller told of the nominal rig, on the rig ``rig_name``."""
    sc = SCENARIOS[scenario]
    sensors, valve = rig(rig_name, sc.plant)
    told = PMAJointEnv(scenario=sc, sensors="realistic", valve_dynamics="realistic")
    env = PMAJointEnv(scenario=sc, sensors=sensors, valve_dynamics=valve)
    t0 = time.perf_counter()
    traj = rollout(env, Believing(make(sc), told), seed=0)
    late = traj.error[traj.t >= RMS_FROM]
    return {"scenario": scenario, "rig": rig_name,
            "rms_error_from_0.5s": metrics.rms(late) if not traj.terminated else math.nan,
            "terminated": bool(traj.terminated), "termination_reason": traj.termination_reason or "",
            "end_time": float(traj.t[-1]), "wall_s": round(time.perf_counter() - t0, 2)}


FIELDS = ("scenario", "rig", "controller", "rms_error_from_0.5s", "terminated", "termination_reason",
          "end_time", "wall_s")


def read_rows(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with path.open() as f:
        return [{**r, "rms_error_from_0.5s": float(r["rms_error_from_0.5s"]),
                 "terminated": r["terminated"] == "True", "end_time": float(r["end_time"])}
                for r in csv.DictReader(f)]


def write_rows(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)


def cell(r: dict | None) -> str:
    if r is None:
        return "not run"
    if r["terminated"]:
        return f"ended at {r['end_time']:.2f} s ({r['termination_reason']})"
    return f"{r['rms_error_from_0.5s'] * 1e3:.2f}"


def markdown(rows: list[dict], names: list[str], ctrls: list[str], command: str) -> str:
    find = {(r["scenario"], r["rig"], r["controller"]): r for r in rows}
    lines = ["# Robustness of the rig-ready controllers", "", f"Made by `{command}`.", "",
             "Each controller is told of the nominal realistic rig and runs on the rig of the column "
             "group; RMS angle error from 0.5 s in mrad, or where the run left the working range. Rigs: "
             "`delay+1` one more sample of sensing delay, "
             f"`valve-50Hz` the valve's lag at {SLOW_VALVE_HZ:g} Hz, "
             f"`noise-x2` {NOISE_FACTOR:g}x the noise (pressure 6 kPa; the angle encoder has none beyond its "
             f"step), `offset+30kPa` the pressure offset {OFFSET_SHIFT / 1e3:g} kPa above the nominal.", "",
             "## Summary", "",
             "Early ends of the runs made, and the largest and median RMS error (mrad) of the runs "
             "that stayed in range.", "", "| controller | " + " | ".join(RIGS) + " |",
             "|---|" + "---|" * len(RIGS)]
    for c in ctrls:
        cells = []
        for g in RIGS:
            rs = [find[(s, g, c)] for s in names if (s, g, c) in find]
            if not rs:
                cells.append("not run")
                continue
            ok = [r["rms_error_from_0.5s"] * 1e3 for r in rs if not r["terminated"]]
            ends = sum(r["terminated"] for r in rs)
            spread = f"; max {max(ok):.2f}, median {float(np.median(ok)):.2f}" if ok else ""
            cells.append(f"{ends}/{len(rs)} ended{spread}")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    for g in RIGS:
        lines += ["", f"## Rig `{g}`", "", "| scenario | " + " | ".join(ctrls) + " |",
                  "|---|" + "---|" * len(ctrls)]
        lines += [f"| {s} | " + " | ".join(cell(find.get((s, g, c))) for c in ctrls) + " |" for s in names]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/robustness", help="path stem: writes OUT.csv and OUT.md")
    ap.add_argument("--pid", default=None, metavar="DIR",
                    help="a `pma-gym sweep --kind baseline --baseline rig-pid` folder: the rig PID's gains "
                         "(default baselines.rig_pid.RIG_GAINS)")
    ap.add_argument("--agent", default=None, metavar="DIR", help="an agent folder you made or trust")
    ap.add_argument("--scenarios", nargs="+", default=SCENARIO_NAMES, choices=SCENARIO_NAMES, metavar="NAME",
                    help="thesis joint scenarios (default thesis-6 ... thesis-15)")
    ap.add_argument("--rigs", nargs="+", default=list(RIGS), choices=RIGS, metavar="RIG",
                    help=f"rigs, of {list(RIGS)} (default all)")
    ap.add_argument("--controllers", nargs="+", default=None,
                    help="names of the controllers to run (default all)")
    ap.add_argument("--resume", action="store_true", help="keep the rows of OUT.csv and run the others")
    args = ap.parse_args(argv)
    gains = None
    if args.pid:
        from baselines.specs import parse

        gains = parse(args.pid).gains
    ctrls = controllers(gains, args.agent)
    chosen = args.controllers or [c for c in ctrls if c != UNTUNED]
    bad = [c for c in chosen if c not in ctrls]
    if bad:
        ap.error(f"--controllers {bad} are not allowed; valid names are {list(ctrls)}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    csv_path = out.with_suffix(".csv")
    rows = read_rows(csv_path) if args.resume else []
    done = {(r["scenario"], r["rig"], r["controller"]) for r in rows}
    tasks = [(s, g, c) for s in args.scenarios for g in args.rigs for c in chosen if (s, g, c) not in done]
    for s, g, c in tqdm(tasks, desc="runs", file=sys.stderr):
        rows.append({**run_one(s, g, ctrls[c]), "controller": c})
        write_rows(csv_path, rows)  # after each run: an interrupted table keeps what it made
    flags = (f" --pid {args.pid}" if args.pid else "") + (f" --agent {args.agent}" if args.agent else "")
    command = f"python scripts/rig_robustness.py --out {args.out}{flags}"
    order = [c for c in ctrls if any(r["controller"] == c for r in rows)]
    out.with_suffix(".md").write_text(markdown(rows, SCENARIO_NAMES, order, command))
    print(f"wrote {csv_path} and {out.with_suffix('.md')} ({len(rows)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
