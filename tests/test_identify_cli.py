"""``pma-gym identify`` on recordings that cannot determine the parameters, and its messages on
bad files: a report marking them not identifiable (exit 0), or one line naming the file."""

from __future__ import annotations

import numpy as np
import pytest

from pma_gym.apps.cli import main
from pma_gym.model.sensors import Sensors
from pma_gym.params import PMAParams
from pma_gym.sysid.data import write_csv
from pma_gym.sysid.excitation import read_sensors, record
from pma_gym.sysid.fit import FITTABLE

DURATION, DT = 1.0, 1e-3  # short recordings: the fits stay fast


def _write_recording(path, plant: str, u_exc: np.ndarray) -> dict[str, np.ndarray]:
    """``u_exc`` on the stabilised rig (Table 4.1), read by the sensors of ``pma-gym excite``'s
    defaults; returns the noise-free columns."""
    key = "z" if plant == "length" else "alpha"
    noise, step = (1e-5, 5e-6) if plant == "length" else (2e-4, 1e-4)
    cols = record(plant, u_exc, PMAParams(), DT)
    sensors = Sensors(pressure_noise=200.0, pressure_resolution=50.0, length_noise=noise,
                      length_resolution=step, velocity=False)
    write_csv(path, read_sensors({k: cols[k] for k in ("t", "u", "p", key)}, sensors,
                                 np.random.default_rng(1)))
    return cols


def _constant(path, plant):
    """No excitation: the load rests at its set point, p and z constant under the sensor noise."""
    cols = _write_recording(path, plant, np.zeros(int(DURATION / DT)))
    assert np.ptp(cols["z"]) == 0 and np.ptp(cols["p"]) == 0


def _tiny(path, plant):
    """``pma-gym excite --simulate --amplitude 1e-4``: steps of 0.1 mV."""
    assert main(["excite", "--simulate", "--amplitude", "1e-4", "--duration", str(DURATION), "--plant", plant,
                 "--out", str(path)]) == 0


def _sticking(path, plant):
    """The closed loop on its set point with one 10 ms kick of 1 V: the load breaks away once and
    sticks the rest of the time (the length holds still in more than 95 % of the steps)."""
    n = int(1.5 * DURATION / DT)
    u = np.zeros(n)
    u[n // 3:n // 3 + 10] = 1.0
    cols = _write_recording(path, plant, u)
    moving = np.diff(cols["z"]) != 0
    assert 0 < moving.mean() < 0.05


@pytest.mark.parametrize("plant", ["length", "joint"])
@pytest.mark.parametrize("make", [_constant, _tiny, _sticking])
def test_a_load_that_barely_moves_gives_a_report_of_parameters_not_identifiable(tmp_path, capsys, make,
                                                                                  plant):
    """Every parameter fitted at once: a report (exit 0), no linear-algebra error; each parameter
    marked not identifiable with its reason, or given with an interval that, widened to twice its
    width about the estimate, holds the rig's value (Table 4.1: what little the recording shows
    must be true; twice, since of some 50 such 95 % intervals a few miss by chance)."""
    data = tmp_path / "rec.csv"
    make(data, plant)
    out = tmp_path / "out"
    rc = main(["identify", str(data), "--plant", plant, "--fit", ",".join(FITTABLE), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "error" not in err
    report = (out / "report.md").read_text()
    rows = {line.split(" | ")[0][2:]: line.split(" | ") for line in report.splitlines()
            if line.startswith("| ") and " | " in line}
    unknown = [name for name in FITTABLE if rows[name][3].startswith("no: ") and len(rows[name][3]) > 10]
    for name in set(FITTABLE) - set(unknown):
        value = float(rows[name][1])
        low, high = (float(v) for v in rows[name][2].strip("[]").split(", "))
        truth = getattr(PMAParams(), name)
        assert value * (low / value) ** 2 <= truth <= value * (high / value) ** 2, rows[name]
    assert "Not identifiable from this recording" in report


def _identify_error(tmp_path, capsys, data) -> str:
    rc = main(["identify", str(data), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert err.startswith("pma-gym identify: error: ")
    return err


def test_a_binary_file_is_refused_naming_it_and_what_is_expected(tmp_path, capsys):
    data = tmp_path / "rec.csv"
    data.write_bytes(bytes(range(128, 256)) * 4)  # no UTF-8 text
    err = _identify_error(tmp_path, capsys, data)
    assert repr(str(data)) in err and "not text" in err and "header row" in err and "codec" not in err
    data.write_bytes(b"\0" * 500)  # UTF-8, but NUL bytes: no CSV either
    err = _identify_error(tmp_path, capsys, data)
    assert repr(str(data)) in err and "NUL" in err and "\\x00" not in err


def test_a_binary_parameter_file_is_refused_naming_it(tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_bytes(bytes(range(128, 256)))
    data = tmp_path / "rec.csv"
    data.write_text("t,u,p,z\n0,0,200000,0.065\n0.001,0,200000,0.065\n")
    assert main(["identify", str(data), "--params", str(params), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert repr(str(params)) in err and "not text" in err and "codec" not in err


def test_time_going_backwards_prints_plain_numbers_and_the_file(tmp_path, capsys):
    t = np.arange(10) * 1e-3
    t[5] = 0.003  # row 6 goes back to 3 ms after 4 ms
    data = tmp_path / "rec.csv"
    data.write_text("t,u,p,z\n" + "".join(f"{x:.3f},0,200000,0.065\n" for x in t))
    err = _identify_error(tmp_path, capsys, data)
    assert repr(str(data)) in err
    assert "column 't' row 6: time 0.003 s does not increase (previous row 0.004 s)" in err


@pytest.mark.parametrize("column, value, fragment", [
    ("u", 7.5, "voltage 7.5 V"), ("p", -3.0, "pressure -3.0 Pa"), ("z", 0.2, "length 0.2 m"),
    ("z", float("nan"), "nan is not a finite number"),
])
def test_out_of_range_values_print_plain_numbers(tmp_path, capsys, column, value, fragment):
    cols = {"t": np.arange(10) * 1e-3, "u": np.zeros(10), "p": np.full(10, 2e5), "z": np.full(10, 0.065)}
    cols[column][4] = value
    data = tmp_path / "rec.csv"
    write_csv(data, cols)
    err = _identify_error(tmp_path, capsys, data)
    assert fragment in err and "np.float64" not in err


@pytest.mark.parametrize("changes, fragment", [
    ({"h": 0.07}, "min(z_max, h/sqrt(3)) = 0.0404"),  # 0.07 / sqrt(3) = 0.04041 m
    ({"c": np.float64(-1.0)}, "PMAParams.c = -1.0 is outside"),
    ({"ps": 5e4}, "ps = 50000.0 Pa must be above the ambient pressure p0 = 101325.0 Pa"),
])
def test_parameter_messages_print_plain_numbers(changes, fragment):
    with pytest.raises(ValueError) as err:
        PMAParams(**changes)
    assert fragment in str(err.value) and "np.float64" not in str(err.value)
