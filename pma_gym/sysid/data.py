"""Recorded identification data: loading a CSV and checking it before any fit.

A recording has time ``t`` [s], the applied valve voltage ``u`` [V], the absolute muscle
pressure ``p`` [Pa] and the output: the muscle length ``z`` [m] (length plant) or the joint
angle ``alpha`` [rad] (joint plant). Every check raises a ``ValueError`` naming the column and
the first bad row (row 1 = the first data row under the header), so that no fit runs on garbage.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pma_gym.model.load import joint_angle, joint_length
from pma_gym.params import PMAParams
from pma_gym.plants import plant_kind

OUTPUT_COLUMN = {"length": "z", "joint": "alpha"}


@dataclass(frozen=True)
class Recording:
    """One checked recording: equally long float arrays, time strictly increasing.

    ``y`` is the output as recorded (z in m or alpha in rad); ``z`` is the muscle length, for the
    joint mapped from alpha through the joint geometry (thesis eq. 4.43).
    """

    plant: str
    t: np.ndarray
    u: np.ndarray
    p: np.ndarray
    y: np.ndarray
    z: np.ndarray

    @property
    def dt(self) -> float:
        """The median sample time [s]."""
        return float(np.median(np.diff(self.t)))


def _bad_row(ok: np.ndarray) -> int:
    return int(np.flatnonzero(~ok)[0]) + 1


def _num(x: float) -> str:
    """A value as a message prints it: the plain float (``4.0``, not ``np.float64(4.0)``)."""
    return repr(float(x))


def check_recording(
    plant: str,
    columns: dict[str, np.ndarray],
    params: PMAParams | None = None,
    u_max: float = 5.0,
    n_params: int = 0,
) -> Recording:
    """Validate recorded columns and return a ``Recording``.

    Args:
        plant: ``"length"`` (needs column ``z``) or ``"joint"`` (needs ``alpha``).
        columns: column name -> 1-D array; ``t``, ``u``, ``p`` and the output are required.
        params: the geometry the ranges are checked against (default Table 4.1).
        u_max: the valve's voltage range is [-u_max, u_max] V.
        n_params: the number of parameters to fit; fewer samples than that is an error.

    Raises:
        ValueError naming the column and the first bad row for: a missing column, a non-finite
        value, time that does not strictly increase, a voltage outside [-u_max, u_max], a
        non-positive pressure, a length (or angle) outside the plant's working range, and fewer
        samples than parameters.
    """
    if plant not in OUTPUT_COLUMN:
        raise ValueError(f"plant = {plant!r}; valid plants are {sorted(OUTPUT_COLUMN)}")
    params = params or PMAParams()
    out = OUTPUT_COLUMN[plant]
    need = ("t", "u", "p", out)
    missing = [c for c in need if c not in columns]
    if missing:
        raise ValueError(
            f"missing column(s) {missing}; a {plant} recording needs columns {list(need)} "
            f"(found {sorted(columns)})"
        )
    data = {}
    for c in need:
        try:
            data[c] = np.asarray(columns[c], dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"column {c!r} holds values that are not numbers") from None
    n = len(data["t"])
    for c in need:
        if len(data[c]) != n:
            raise ValueError(f"column {c!r} has {len(data[c])} values, column 't' has {n}")
        finite = np.isfinite(data[c])
        if not finite.all():
            row = _bad_row(finite)
            raise ValueError(f"column {c!r} row {row}: {_num(data[c][row - 1])} is not a finite number")
    if n < max(n_params, 2):
        raise ValueError(
            f"{n} samples are fewer than the {max(n_params, 2)} needed (at least one per fitted "
            "parameter, and two to have a time step)"
        )
    increasing = np.diff(data["t"]) > 0
    if not increasing.all():
        row = _bad_row(increasing) + 1
        raise ValueError(
            f"column 't' row {row}: time {_num(data['t'][row - 1])} s does not increase "
            f"(previous row {_num(data['t'][row - 2])} s)"
        )
    in_range = np.abs(data["u"]) <= u_max
    if not in_range.all():
        row = _bad_row(in_range)
        raise ValueError(
            f"column 'u' row {row}: voltage {_num(data['u'][row - 1])} V is outside the valve range "
            f"[-{u_max:g}, {u_max:g}] V"
        )
    positive = data["p"] > 0
    if not positive.all():
        row = _bad_row(positive)
        raise ValueError(f"column 'p' row {row}: pressure {_num(data['p'][row - 1])} Pa must be > 0 "
                         "(absolute)")
    kind = plant_kind(plant)
    lo, hi = float(params.z_min), float(kind.upper_edge(params))
    if not kind.output_is_length:
        z = joint_length(data["alpha"], params)
        a_lo, a_hi = float(joint_angle(hi, params)), float(joint_angle(lo, params))
        ok = (data["alpha"] > a_lo) & (data["alpha"] < a_hi)
        if not ok.all():
            row = _bad_row(ok)
            raise ValueError(
                f"column 'alpha' row {row}: angle {_num(data['alpha'][row - 1])} rad is outside the joint's "
                f"working range ({a_lo:g}, {a_hi:g}) rad (lengths z_min ... z0)"
            )
    else:
        z = data["z"]
        ok = (z > lo) & (z < hi)
        if not ok.all():
            row = _bad_row(ok)
            raise ValueError(
                f"column 'z' row {row}: length {_num(z[row - 1])} m is outside the plant's working range "
                f"({lo:g}, {hi:g}) m (z_min, min(z_max, h/sqrt(3)))"
            )
    return Recording(plant, data["t"], data["u"], data["p"], data[out], np.asarray(z, dtype=float))


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a CSV with a header row, as float arrays (a cell that is no number: ValueError)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"data file {str(path)!r} does not exist")
    name = repr(str(path))
    expected = "expected a CSV text file with a header row of column names (t, u, p and z or alpha)"
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"data file {name} is not text (byte {exc.start} is not UTF-8); {expected}") \
            from None
    if "\0" in text:
        raise ValueError(f"data file {name} is not text (it holds NUL bytes); {expected}")
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ValueError(f"data file {name} is empty; {expected}") from None
    rows = [r for r in reader if r]
    cols: dict[str, list[float]] = {h: [] for h in header}
    for i, row in enumerate(rows, start=1):
        if len(row) != len(header):
            raise ValueError(f"data file {name} row {i} has {len(row)} fields, the header has {len(header)}")
        for h, cell in zip(header, row, strict=True):
            try:
                cols[h].append(float(cell))
            except ValueError:
                raise ValueError(f"data file {name} column {h!r} row {i}: {cell!r} is not a number") from None
    return {h: np.asarray(v) for h, v in cols.items()}


def load_recording(path: str | Path, plant: str, params: PMAParams | None = None, u_max: float = 5.0,
                   n_params: int = 0) -> Recording:
    """``read_csv`` then ``check_recording`` (whose messages then name the file)."""
    columns = read_csv(path)
    try:
        return check_recording(plant, columns, params, u_max, n_params)
    except ValueError as exc:
        raise ValueError(f"data file {str(path)!r}: {exc}") from None


def write_csv(path: str | Path, columns: dict[str, np.ndarray]) -> None:
    """Write equally long columns under a header row (full float precision)."""
    names = list(columns)
    arrays = [np.asarray(columns[c], dtype=float) for c in names]
    with Path(path).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in zip(*arrays, strict=True):
            w.writerow([repr(float(v)) for v in row])
