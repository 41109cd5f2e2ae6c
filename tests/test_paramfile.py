"""``--params F``: a fitted parameter file drives train and benchmark; bad files are refused clearly."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from pma_gym.paramfile import load_params
from pma_gym.params import PMAParams

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pma_gym(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pma_gym", *args], capture_output=True, text=True, cwd=ROOT)


@pytest.fixture
def files(tmp_path):
    paths = {
        "list": "- 1\n- 2\n",
        "unknown": "c: 1.3e-07\nspring: 3.0\n",
        "text": "c: big\n",
        "negative": "K: -3.0\n",
        "good": "c: 1.3e-07\nK: 60.0\nms: 1.2\n",
    }
    for name, text in paths.items():
        (tmp_path / f"{name}.yaml").write_text(text)
    return tmp_path


@pytest.mark.parametrize("name, fragments", [
    ("missing", ["does not exist", "missing.yaml"]),
    ("list", ["list.yaml", "mapping of parameter names"]),
    ("unknown", ["unknown parameter(s) ['spring']", "valid names are", "'zdot_thr'"]),
    ("text", ["c = 'big' is not a number"]),
    ("negative", ["K", "-3.0"]),
])
def test_bad_parameter_files_are_refused_naming_the_problem(files, name, fragments):
    with pytest.raises((ValueError, FileNotFoundError)) as err:
        load_params(files / f"{name}.yaml")
    for f in fragments:
        assert f in str(err.value)


@pytest.mark.parametrize("command", [
    ["benchmark", "--baselines", "pid", "--scenarios", "thesis-6", "--no-plots", "--out", "unused"],
    ["train", "--algo", "ppo", "--out", "unused"],
])
def test_train_and_benchmark_refuse_an_unknown_name_before_running(files, command):
    proc = pma_gym(*command, "--params", str(files / "unknown.yaml"))
    assert proc.returncode == 2
    assert f"pma-gym {command[0]}: error:" in proc.stderr and "'spring'" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_good_file_gives_numbers(files):
    assert load_params(files / "good.yaml") == {"c": 1.3e-07, "K": 60.0, "ms": 1.2}
    assert load_params(None) == {}


def test_training_envs_take_the_file_as_their_plant():
    from train.config import load_hyperparams
    from train.train import with_plant_params

    params = {"c": 1.3e-07, "K": 60.0, "ms": 1.2, "F_thr": 0.3}
    hp = with_plant_params(load_hyperparams("ppo", "pma_gym/PMALength-v0", residual=True), params)
    assert hp["env_kwargs"]["params"] == params
    assert hp["env_kwargs"]["error_weight"] == 1.0  # the YAML's other env arguments stay
    assert hp["scenario"]["mass"] == [1.2, 1.2] and hp["scenario"]["F_thr"] == [0.3, 0.3]
    assert hp["scenario"]["ps"] == [202650.0, 506625.0]  # not in the file: still randomised
    assert hp["residual"]["nominal"]["c"] == 1.3e-07 and hp["residual"]["nominal"]["ms"] == 1.2


def test_benchmark_plant_and_nominal_controller_use_the_file():
    from baselines.specs import build
    from pma_gym.evaluation import run_one
    from pma_gym.model.statics import equilibrium_pressure
    from pma_gym.scenarios import THESIS_SCENARIOS, nominal_params

    scenario = THESIS_SCENARIOS["thesis-2"]  # sets ms = 1.5 kg itself
    params = {"K": 60.0, "c": 1.3e-07}
    base = PMAParams().with_changes(**params)
    nominal = nominal_params(scenario, base)
    assert (nominal.K, nominal.c, nominal.ms) == (60.0, 1.3e-07, 1.5)
    _, traj = run_one(build("flatness-nominal", scenario, base), scenario, 0, params)
    truth = scenario.initial_params(base)  # the scenario's own parameters on the file's
    p_fit = float(equilibrium_pressure(traj.z[0], truth))
    p_table = float(equilibrium_pressure(traj.z[0], scenario.initial_params()))
    assert abs(p_fit - p_table) > 1e3  # the premise: K and c move the rest pressure
    assert traj.p[0] == pytest.approx(p_fit, rel=1e-9)
    assert np.isfinite(traj.y).all()
