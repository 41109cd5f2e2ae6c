"""Open-loop model-validation figures of thesis section 4.4 and the static characteristics.

* Fig. 4.10 / 4.11: step U = 0 -> 0.02 V at t = 0, and the impulse that closes the valve again
  at t = 0.25 s; length and pressure, viscous vs Karnopp friction, ms = 1 kg.
* Fig. 4.12 / 4.13: the same with Karnopp friction for ms = 0.5, 1.0, 1.5 kg; impulse ends at
  0.35 s.
* Fig. 4.14 / 4.15: the joint angle and pressure, Karnopp, ms = 0.5, 0.75, 1.0 kg (the thesis
  does not list its joint masses; these span the joint experiments of chapter 5); impulse ends
  at 0.35 s.
* Fig. 4.3: muscle force Fm = (p - p0)*dV/dz (4.12) over the length for several pressures.
* Fig. 4.7: muscle length over the joint angle (4.43) for three link lengths.
* Fig. 4.9: external force Fext (4.47) over the joint angle for several masses.

Every run starts at rest at z = 0.065 m with the equilibrium pressure (4.48). The open loop is
unstable: the runs end when the length reaches z_min (the env terminates there); the figures
mark that point. Karnopp thresholds F_thr = 0.5 N, zdot_thr = 1e-4 m/s (Table 4.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pma_gym.model.load import joint_external_force, joint_length
from pma_gym.model.muscle import muscle_force
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS
from pma_gym.references import Constant
from pma_gym.rollout import Trajectory, rollout
from pma_gym.scenarios import Scenario

U_STEP = 0.02  # V (thesis 4.4.2)
DURATION = 0.6  # s: every run reaches z_min before
#: each run's constant reference: the output at z_init = 0.065 m as the figures give it
START_OUTPUT = {"length": 0.065, "joint": 1.066}


class OpenLoopInput:
    """U = ``u`` for t < ``t_off`` (a step when ``t_off`` is None), 0 afterwards (policy protocol)."""

    control_period: float | None = None

    def __init__(self, u: float = U_STEP, t_off: float | None = None) -> None:
        self.u, self.t_off = float(u), t_off

    def reset(self, env: Any = None) -> None:
        pass

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        on = self.t_off is None or info["t"] < self.t_off - 1e-12
        return np.array([self.u if on else 0.0], dtype=np.float32)


@dataclass(frozen=True)
class OpenLoopRun:
    """One open-loop run: which figure, the curve label, plant, friction, mass and input."""

    figure: str
    label: str
    plant: str
    friction: str
    ms: float
    t_off: float | None

    def scenario(self) -> Scenario:
        ref = Constant(START_OUTPUT[self.plant])
        return Scenario(f"openloop-{self.figure}-{self.label}", self.plant, ref, DURATION,
                        {"ms": self.ms}, (), 0.065, self.friction, f"Fig. {self.figure}")


def _runs() -> list[OpenLoopRun]:
    out = []
    for fig, t_off in (("4.10", None), ("4.11", 0.25)):
        for fr in ("viscous", "karnopp"):
            out.append(OpenLoopRun(fig, fr, "length", fr, 1.0, t_off))
    for fig, t_off in (("4.12", None), ("4.13", 0.35)):
        for m in (0.5, 1.0, 1.5):
            out.append(OpenLoopRun(fig, f"{m} kg", "length", "karnopp", m, t_off))
    for fig, t_off in (("4.14", None), ("4.15", 0.35)):
        for m in (0.5, 0.75, 1.0):
            out.append(OpenLoopRun(fig, f"{m} kg", "joint", "karnopp", m, t_off))
    return out


OPENLOOP_RUNS: tuple[OpenLoopRun, ...] = tuple(_runs())
FIGURE_TITLES = {
    "4.10": "Step response, U = 0 -> 0.02 V, ms = 1 kg",
    "4.11": "Impulse response, U = 0.02 V until 0.25 s, ms = 1 kg",
    "4.12": "Step response, Karnopp, several masses",
    "4.13": "Impulse response (0.35 s), Karnopp, several masses",
    "4.14": "Joint step response, Karnopp, several masses",
    "4.15": "Joint impulse response (0.35 s), Karnopp, several masses",
}


def simulate(run: OpenLoopRun, valve: str = "thesis") -> Trajectory:
    """Simulate one open-loop run until z_min or ``DURATION``."""
    env = PLANTS[run.plant].env_class()(scenario=run.scenario(), valve=valve)
    return rollout(env, OpenLoopInput(U_STEP, run.t_off))


def value_at(traj: Trajectory, t: float, what: str = "z") -> float:
    """The recorded ``what`` (z, y, p) at the sample nearest t (NaN after the run ended)."""
    if t > traj.t[-1] + 1e-9:
        return math.nan
    return float(getattr(traj, what)[int(np.argmin(np.abs(traj.t - t)))])


def openloop_table(trajs: dict[OpenLoopRun, Trajectory]) -> list[dict[str, Any]]:
    """One row per run: figure, label, length at 0.25 s, time it reached z_min (NaN if not)."""
    rows = []
    for run, tr in trajs.items():
        rows.append(dict(
            figure=run.figure, label=run.label, plant=run.plant, friction=run.friction, ms=run.ms,
            t_off=run.t_off if run.t_off is not None else math.nan,
            z_at_0_25=value_at(tr, 0.25, "z"), p_at_0_25_bar=value_at(tr, 0.25, "p") / 1e5,
            t_end=float(tr.t[-1]), reached_z_min=tr.termination_reason == "length_below_min",
        ))
    return rows


def plot_openloop(trajs: dict[OpenLoopRun, Trajectory], out: Path, dpi: int = 90) -> list[Path]:
    """Fig. 4.10-4.15: output and pressure over time per figure; the end at z_min is marked."""
    import matplotlib.pyplot as plt

    files = []
    for fig_id, title in FIGURE_TITLES.items():
        runs = [r for r in trajs if r.figure == fig_id]
        fig, (ax_y, ax_p) = plt.subplots(2, 1, figsize=(6.5, 5.0), sharex=True)
        for r in runs:
            tr = trajs[r]
            y = tr.y * PLANTS[r.plant].plot_scale
            (line,) = ax_y.plot(tr.t, y, label=r.label)
            ax_p.plot(tr.t, tr.p / 1e5, color=line.get_color())
            if tr.termination_reason == "length_below_min":
                ax_y.plot(tr.t[-1], y[-1], "x", color=line.get_color(), ms=8)
                ax_p.plot(tr.t[-1], tr.p[-1] / 1e5, "x", color=line.get_color(), ms=8)
        if runs and runs[0].t_off is not None:
            for ax in (ax_y, ax_p):
                ax.axvline(runs[0].t_off, color="grey", ls=":", lw=1)
        ax_y.set_ylabel(PLANTS[runs[0].plant].axis_label)
        ax_p.set_ylabel("pressure [bar]")
        ax_p.set_xlabel("t [s]")
        ax_y.legend(loc="best", fontsize=8)
        ax_y.set_title(f"Fig. {fig_id}: {title}\n(x: reached z_min = 52 mm, the run ends)", fontsize=9)
        for ax in (ax_y, ax_p):
            ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"fig_{fig_id.replace('.', '_')}.png"
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        files.append(path)
    return files


def finish_figure(fig: Any, ax: Any, xlabel: str, ylabel: str, title: str, path: Path, dpi: int) -> Path:
    """Label, save and close one static figure."""
    import matplotlib.pyplot as plt

    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def plot_static(out: Path, dpi: int = 90) -> list[Path]:
    """Fig. 4.3, 4.7, 4.9: static characteristics of muscle and joint."""
    import matplotlib.pyplot as plt

    par = PMAParams()
    files = []
    # Fig. 4.3: muscle force over length for several absolute pressures (the thesis: 1.5-5 atm;
    # here in bar, as every other pressure of the reports)
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    z = np.linspace(par.z_min, float(par.z_upper), 200)
    for p_bar in (1.5, 2.0, 2.5, 3.0, 4.0, 5.0):
        ax.plot(z * 1e3, muscle_force(p_bar * 1e5, z, par), label=f"p = {p_bar:g} bar")
    files.append(finish_figure(fig, ax, "muscle length z [mm]", "muscle force Fm [N]",
                         "Fig. 4.3: static muscle force Fm = (p - p0) dV/dz (4.12)",
                         out / "fig_4_3.png", dpi))
    # Fig. 4.7: length over joint angle for three link lengths
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    alpha = np.linspace(0.0, math.pi, 200)
    for link in (0.08, 0.10, 0.12):
        ax.plot(alpha, joint_length(alpha, par.with_changes(L=link)) * 1e3, label=f"L = {link * 100:g} cm")
    ax.axhline(par.z_min * 1e3, color="grey", ls=":", lw=1)
    ax.text(0.05, par.z_min * 1e3 + 0.5, "z_min", fontsize=8, color="grey")
    files.append(finish_figure(fig, ax, "joint angle alpha [rad]", "muscle length z [mm]",
                         "Fig. 4.7: muscle length over joint angle (4.43), z0 = 79 mm",
                         out / "fig_4_7.png", dpi))
    # Fig. 4.9: external force over joint angle for several masses
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    alpha = np.linspace(0.1, 1.5, 200)
    for m in (0.5, 0.75, 1.0, 1.5):
        pm = par.with_changes(ms=m)
        ax.plot(alpha, joint_external_force(joint_length(alpha, pm), pm), label=f"ms = {m:g} kg")
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_ylim(-15, 60)
    files.append(finish_figure(fig, ax, "joint angle alpha [rad]", "external force Fext [N]",
                         "Fig. 4.9: external force of the joint (4.47); undefined at alpha = 0",
                         out / "fig_4_9.png", dpi))
    return files
