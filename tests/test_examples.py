"""Every script in examples/ runs at its tiny budget (--quick) and writes only into its --out."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted(p for p in (ROOT / "examples").glob("*.py") if not p.name.startswith("_"))
#: what each example writes into --out (besides nothing else)
WRITES = {
    "flatness_thesis.py": {"flatness_thesis-6.png"},
    "rig_observer.py": {"rig_observer_thesis-2.png"},
    "fit_recording.py": {"recorded.csv"},
    "train_residual.py": {"agent", "benchmark"},
}
NEEDS_TRAINING = {"train_residual.py"}


def test_every_example_is_listed():
    assert {p.name for p in EXAMPLES} == set(WRITES)


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs_quick_and_writes_only_into_out(script, tmp_path):
    if script.name in NEEDS_TRAINING:
        pytest.importorskip("stable_baselines3")
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "MPLBACKEND": "Agg"}
    res = subprocess.run([sys.executable, str(script), "--quick", "--out", str(out)], cwd=tmp_path, env=env,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-3000:]
    assert {p.name for p in out.iterdir()} == WRITES[script.name]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # nothing beside --out either
    assert "Traceback" not in res.stderr
    if script.name == "fit_recording.py":  # one line per parameter of its rig, with its interval
        fitted = [line.split()[0] for line in res.stdout.splitlines() if "95 % interval" in line]
        assert sorted(fitted) == ["C", "K", "c", "chi"]
