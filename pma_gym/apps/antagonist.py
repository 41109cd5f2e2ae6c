"""``pma-gym antagonist``: the antagonistic joint's reference runs beside an independent prototype.

Runs the MIMO flatness controller (``baselines.antagonist``) on the reference runs of
docs/model.md 11.6 and writes ``OUT/report.md`` (the static figures, a table of every run with the
prototype's figures beneath as the targets, and the checks the runs must pass) and
``OUT/fig_step.png`` (the step run). The folder is replaced as a whole when the run completes.
"""

from __future__ import annotations

import argparse
import shlex
import time
from pathlib import Path
from typing import Any

import numpy as np

from pma_gym.antagonist_reference import SCOPES, karnopp_batch, must_hold, rows, run_batch, static_lines
from pma_gym.antagonist_runs import Trace
from pma_gym.apps.figures import DPI_RANGE, check_dpi
from pma_gym.model import antagonist as ant
from pma_gym.params import PMAParams

DEFAULT_OUT = "out/antagonist"  # ignored by git
MARKER = "report.md"
OWNED = ("fig_step.png",)
HEADER = ("| run | y2 | rms / max [mrad] | p1 [bar g] | p2 [bar g] | u1 [V] | u2 [V] | saturated | other |\n"
          "|---|---|---|---|---|---|---|---|---|")


def _controller(measured: np.ndarray, priority: np.ndarray, output: str, valve: str) -> Any:
    from baselines.antagonist import AntagonistFlatness

    # nominal knowledge equals the oracle's on these runs but for the unannounced mass step
    return AntagonistFlatness(PMAParams(), ant.AntagonistParams(), "nominal", measured, output, valve,
                              priority=priority)


def plot_step(trace: Trace, path: Path, dpi: int) -> None:
    """The step run: angle and its reference, the error, both pressures and both voltages."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    i = next(k for k, r in enumerate(trace.runs) if r.name == "step")
    end = trace.t <= trace.runs[i].duration + 1e-12
    t, p0 = trace.t[end], PMAParams().p0
    fig, ax = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    ax[0].plot(t, trace.theta_ref[end, i], "k--", label="reference")
    ax[0].plot(t, trace.theta[end, i], label="theta")
    ax[0].set_ylabel("angle [rad]")
    ax[0].legend()
    ax[1].plot(t, 1e3 * (trace.theta[end, i] - trace.theta_ref[end, i]))
    ax[1].set_ylabel("error [mrad]")
    for p, name in ((trace.p1, "p1"), (trace.p2, "p2")):
        ax[2].plot(t, (p[end, i] - p0) / 1e5, label=name)
    ax[2].set_ylabel("pressure [bar g]")
    ax[2].legend()
    for u, name in ((trace.u1, "u1"), (trace.u2, "u2")):
        ax[3].step(t[:-1], u[end[1:], i], where="post", label=name)
    ax[3].set_ylabel("voltage [V]")
    ax[3].set_xlabel("t [s]")
    ax[3].legend()
    fig.suptitle("antagonistic joint, step 0 -> 0.8 rad, MIMO flatness control")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def report(valve: str, scope: str, stiffness: bool) -> tuple[list[str], Trace, list[tuple[str, str, bool]]]:
    """The report's lines, the output-(a) batch (for the figure) and the checks."""
    params, joint = PMAParams(), ant.AntagonistParams()
    lines = ["## Static figures", "", "```", *static_lines(params, joint), "```", "",
             f"## Reference runs ({valve} valve)", "",
             "Each run's figures, with the independent prototype's beneath where it gives them: these",
             "are the targets. Errors over each run's window; pressures, voltages over the whole run.", "",
             HEADER]
    sigma = run_batch(_controller, valve, "sigma", params, joint, scope)
    lines += rows(sigma, "sigma", params, joint)
    if stiffness:
        s_batch = run_batch(_controller, valve, "stiffness", params, joint, scope)
        lines += rows(s_batch, "stiffness", params, joint)
    if scope == "all":
        lines += rows(karnopp_batch(_controller, valve, params, joint), "sigma", params, joint)
    checks = must_hold(sigma, params, joint)
    lines += ["", "## Checks", "", "| must hold | here | holds |", "|---|---|---|"]
    lines += [f"| {claim} | {here} | {'yes' if ok else 'NO'} |" for claim, here, ok in checks]
    return lines, sigma, checks


def _check(args: argparse.Namespace) -> None:
    check_dpi(args.dpi)


def _handle(args: argparse.Namespace) -> int:
    from pma_gym.output import atomic_output_dir

    _check(args)
    start = time.perf_counter()
    with atomic_output_dir(args.out, MARKER, OWNED) as tmp:
        lines, sigma, checks = report(args.valve, args.runs, not args.no_stiffness)
        command = shlex.join(["pma-gym", "antagonist", "--out", str(args.out), "--valve", args.valve,
                              "--runs", args.runs, *(["--no-stiffness"] if args.no_stiffness else [])])
        head = ["# Antagonistic joint: reference runs", "", f"Command: `{command}`", "",
                "![step](fig_step.png)", ""]
        (tmp / MARKER).write_text("\n".join(head + lines) + "\n")
        plot_step(sigma, tmp / "fig_step.png", args.dpi)
    held = sum(ok for _, _, ok in checks)
    print(f"{held}/{len(checks)} checks hold in {time.perf_counter() - start:.1f} s; report: "
          f"{Path(args.out) / MARKER}")
    return 0 if held == len(checks) else 1


def register(subparsers: Any) -> None:
    """Add the ``antagonist`` subcommand to the ``pma-gym`` parser."""
    p = subparsers.add_parser(
        "antagonist", help="run the antagonistic joint's reference runs and write a report",
        description="Run the antagonistic joint's reference runs under the MIMO flatness controller "
                    "(step, sine, co-contraction step, heavier link, the limit scan) and write a "
                    "Markdown report with an independent prototype's figures beside them as the "
                    "targets, and a figure of the step run. Exits 1 if a check fails.")
    p.add_argument("--out", default=DEFAULT_OUT,
                   help=f"output folder, replaced as a whole when the run completes (default {DEFAULT_OUT})")
    p.add_argument("--valve", default="physical", choices=("physical", "thesis"),
                   help="the valve of both muscles (default physical)")
    p.add_argument("--runs", default="all", choices=SCOPES,
                   help="required: the four reference runs and the 0.15 s step with and without the "
                        "angle-first rule (seconds); all: also the limit scan and the step with "
                        "Karnopp friction (about a minute; default all)")
    p.add_argument("--no-stiffness", action="store_true",
                   help="skip the runs with the stiffness S as the co-contraction output")
    p.add_argument("--dpi", type=int, default=90,
                   help=f"PNG resolution, {DPI_RANGE[0]} to {DPI_RANGE[1]} (default 90)")
    p.set_defaults(func=_handle)
