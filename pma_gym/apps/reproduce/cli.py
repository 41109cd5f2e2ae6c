"""``pma-gym reproduce``: the command line and ``reproduce``, which writes one output folder."""

from __future__ import annotations

import argparse
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pma_gym.apps.figures import DPI_RANGE, check_dpi
from pma_gym.apps.reproduce.experiments import select
from pma_gym.apps.reproduce.report import MARKER, valve_comparison, write_reproduction

DEFAULT_OUT = "out/reproduction"  # ignored by git; the committed docs/reproduction is an explicit --out
#: what else reproduce writes (replaced as a whole; other files in --out are kept)
OWNED = ("exp_*.png", "fig_*.png", "metrics.csv", "claims.csv", "openloop.csv", "physical")


def _check(valve: str, jobs: int, dpi: int) -> None:
    if valve not in ("thesis", "physical"):
        raise ValueError(f"valve = {valve!r}; valid valves are ['physical', 'thesis']")
    if not (isinstance(jobs, int) and jobs >= 0):
        raise ValueError(f"jobs = {jobs!r} must be an integer >= 0 (0: one per CPU)")
    check_dpi(dpi)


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
