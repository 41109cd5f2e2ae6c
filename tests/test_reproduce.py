"""The reproduction command: selection, outputs, and the open-loop runs against independent values."""

from __future__ import annotations

import argparse
import csv
import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from pma_gym.apps import openloop, reproduce


def test_select_names():
    assert [e.number for e in reproduce.select(["6", "thesis-2"])] == [2, 6]
    exp1 = reproduce.select(["thesis-1"])
    assert len(exp1) == 1 and len(exp1[0].runs) == 3
    assert reproduce.select(["thesis-1-0.5kg"])[0].number == 1
    assert len(reproduce.select(None)) == 15
    assert sum(len(e.runs) for e in reproduce.select(None)) == 17
    with pytest.raises(ValueError, match="thesis-16"):
        reproduce.select(["thesis-16"])


def test_every_claim_of_spec_section_3_is_checked():
    covered = {c.experiment for c in reproduce.CLAIMS}
    assert covered >= {1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 13, 14, 15}


@pytest.fixture(scope="module")
def exp6(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    parser = argparse.ArgumentParser(prog="pma-gym")
    reproduce.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["reproduce", "--only", "thesis-6", "--out", str(out), "--quiet"])
    assert args.func(args) == 0
    return out


def test_outputs_written(exp6):
    names = {p.name for p in exp6.iterdir()}
    assert {"exp_6.png", "report.md", "metrics.csv", "claims.csv"} <= names
    assert "fig_4_10.png" not in names  # --only skips the open-loop figures
    report = (exp6 / "report.md").read_text()
    assert "pma-gym reproduce --only thesis-6 --out" in report
    rows = list(csv.DictReader(open(exp6 / "metrics.csv")))
    assert [r["run"] for r in rows] == ["thesis-6"]
    assert 0.05 <= abs(float(rows[0]["peak_error_1"])) <= 0.2


def test_exp6_claims_hold(exp6):
    claims = list(csv.DictReader(open(exp6 / "claims.csv")))
    assert claims and all(c["experiment"] == "6" for c in claims)
    assert all(c["holds"] == "True" for c in claims), claims


def test_openloop_step_matches_independent_model():
    """The open-loop check of an independent model: 1 kg, U = 0.02 V from rest at 0.065 m:
    z(0.25 s) = 0.0594 m viscous, 0.0649 m
    Karnopp; the run reaches z_min after roughly 0.3-0.45 s."""
    runs = [r for r in openloop.OPENLOOP_RUNS if r.figure == "4.10"]
    for r in runs:
        tr = openloop.simulate(r)
        want = {"viscous": 0.0594, "karnopp": 0.0649}[r.friction]
        assert openloop.value_at(tr, 0.25, "z") == pytest.approx(want, abs=2e-4)
        assert tr.termination_reason == "length_below_min"
        assert 0.25 < tr.t[-1] < 0.5


def test_openloop_impulse_closes_the_valve():
    pol = openloop.OpenLoopInput(0.02, t_off=0.25)
    assert pol.act(None, {"t": 0.249})[0] == np.float32(0.02)
    assert pol.act(None, {"t": 0.25})[0] == 0.0


def test_static_figures(tmp_path):
    files = openloop.plot_static(tmp_path, dpi=40)
    assert [f.name for f in files] == ["fig_4_3.png", "fig_4_7.png", "fig_4_9.png"]
    assert all(f.stat().st_size > 0 for f in files)


def test_bad_arguments():
    with pytest.raises(ValueError, match="valve"):
        reproduce.reproduce(["6"], valve="leaky")
    with pytest.raises(ValueError, match="jobs"):
        reproduce.reproduce(["6"], jobs=-1)


@pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("pma_gym.apps.benchmark", "train.cli")),
    reason="the pma-gym CLI needs every subcommand module installed",
)
def test_python_m_entry_point(tmp_path):
    res = subprocess.run([sys.executable, "-m", "pma_gym", "reproduce", "--only", "4", "--out",
                          str(tmp_path), "--quiet"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "exp_4.png").exists()


def test_valve_both_writes_the_side_by_side_table(tmp_path):
    from pma_gym.apps.cli import main

    args = ["reproduce", "--only", "thesis-6", "--valve", "both", "--out", str(tmp_path), "--quiet"]
    assert main(args) == 0
    report = (tmp_path / "report.md").read_text()
    assert "## Thesis valve vs physical valve" in report
    row = next(line for line in report.splitlines() if line.startswith("| thesis-6 |") and " / " in line)
    assert row.count(" / ") == 4 and row.endswith("| full 9 s |")
    assert (tmp_path / "physical" / "report.md").exists() and (tmp_path / "physical" / "exp_6.png").exists()


def test_an_experiment_alone_runs_the_runs_its_claims_compare(tmp_path):
    """The F_thr claim of experiment 15 compares experiments 14, 12 and 15: --only 15 runs all three."""
    from pma_gym.apps.cli import main

    assert main(["reproduce", "--only", "15", "--out", str(tmp_path), "--quiet", "--dpi", "50"]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "F_thr 0.15 / 0.5 / 1.0 N" in report
