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

The package: ``experiments`` (the catalogue, the runs, their measured figures), ``claims`` (the
thesis statements and their checks), ``report`` (figures, CSV and ``report.md``) and ``cli``
(``reproduce`` and the subcommand).
"""

from __future__ import annotations

from pma_gym.apps.reproduce.claims import CLAIMS, Claim, evaluate_claims
from pma_gym.apps.reproduce.cli import DEFAULT_OUT, DPI_RANGE, OWNED, register, reproduce
from pma_gym.apps.reproduce.experiments import (
    COMPARISON_STEPS,
    EXPERIMENTS,
    HOLD,
    Experiment,
    run_scenarios,
    select,
    simulate,
    simulate_all,
    summaries,
)
from pma_gym.apps.reproduce.report import (
    COMPARE_KEYS,
    MARKER,
    OPENLOOP_REFERENCE,
    REPORT_KEYS,
    plot_experiment,
    valve_comparison,
    write_report,
    write_reproduction,
)

__all__ = ["CLAIMS", "COMPARE_KEYS", "COMPARISON_STEPS", "DEFAULT_OUT", "DPI_RANGE", "EXPERIMENTS", "HOLD",
           "MARKER", "OPENLOOP_REFERENCE", "OWNED", "REPORT_KEYS", "Claim", "Experiment", "evaluate_claims",
           "plot_experiment", "register", "reproduce", "run_scenarios", "select", "simulate", "simulate_all",
           "summaries", "valve_comparison", "write_report", "write_reproduction"]
