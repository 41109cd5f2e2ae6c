"""Simulate many parameter sets (and many start states) at once on one voltage record.

Every plant of the batch is one (parameter set, window) pair: the multiple-shooting fit starts
each short window from the measured state and runs it open loop on the recorded voltage. The
physics is the model's own: the numba batch kernel of ``pma_gym.model.fast`` where numba is
installed, else ``Plant.step`` on numpy arrays (the same functions, the same numbers to rounding).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.envs.backend import select_backend
from pma_gym.model import fast
from pma_gym.model.plant import Plant
from pma_gym.params import PMAParams
from pma_gym.plants import plant_kind, require


def param_table(param_sets: list[PMAParams]) -> np.ndarray:
    """The ``(N_PAR, N)`` table of ``fast.pack_params`` columns, one per (scalar) parameter set."""
    table = np.empty((fast.N_PAR, len(param_sets)))
    for j, par in enumerate(param_sets):
        fast.pack_params(par, table[:, j])
    return table


def _stepper(plant: str, backend: str) -> Any:
    """The one adapter onto the model: ``step(p, z, zdot, u, table)`` advancing N plants in place.

    Kept in one small function so that a change of the kernels' calling convention is one edit.
    """
    load = plant_kind(plant).load
    if backend == "numba":
        kern = fast.kernels(load, "thesis", "rk4")

        def step(p, z, zdot, u, table, dt, substeps, karnopp):
            kern.step_batch(p, z, zdot, u, table, dt, substeps, karnopp)
    else:
        plants = {True: Plant(load=load, friction="karnopp"), False: Plant(load=load, friction="viscous")}

        def step(p, z, zdot, u, table, dt, substeps, karnopp):
            par = fast.par_columns(table)
            kar = bool(np.all(karnopp))
            with np.errstate(all="ignore"):  # a diverging window is reported by the caller as NaN
                p[:], z[:], zdot[:] = plants[kar].step(p, z, zdot, u, par, dt, substeps)
    return step


def simulate_windows(
    plant: str,
    table: np.ndarray,
    x0: np.ndarray,
    u: np.ndarray,
    dt: float,
    substeps: int = 1,
    friction: str = "karnopp",
    backend: str = "auto",
) -> np.ndarray:
    """Run N plants open loop, plant ``i`` from state ``x0[:, i]`` on voltages ``u[:, i]``.

    Args:
        plant: ``"length"`` or ``"joint"``.
        table: ``(N_PAR, N)`` parameter table (``param_table``).
        x0: ``(3, N)`` start states (p [Pa], z [m], zdot [m/s]).
        u: ``(T, N)`` voltage of each step (zero-order hold over ``dt``).
        dt: sample time [s]; ``substeps`` integration substeps per sample.
        friction: ``"karnopp"`` or ``"viscous"``.
        backend: ``"auto"`` (numba when installed), ``"numba"`` or ``"numpy"``.

    Returns:
        ``(2, T + 1, N)``: pressure and length at the start state and after each step. A plant
        that leaves the model's working range keeps integrating; its values may turn non-finite
        (callers treat that as a bad fit, never as data).
    """
    require(plant, "identifiable", "identification")  # a ValueError naming the supported plants
    if friction not in ("karnopp", "viscous"):
        raise ValueError(f"friction = {friction!r}; valid names are ['karnopp', 'viscous']")
    step = _stepper(plant, select_backend(backend))
    n = table.shape[1]
    p, z, zdot = (np.array(x0[k], dtype=float) for k in range(3))
    karnopp = np.full(n, friction == "karnopp")
    table = np.ascontiguousarray(table)
    out = np.empty((2, u.shape[0] + 1, n))
    out[0, 0], out[1, 0] = p, z
    for k in range(u.shape[0]):
        step(p, z, zdot, np.ascontiguousarray(u[k]), table, dt, substeps, karnopp)
        out[0, k + 1], out[1, k + 1] = p, z
    return out
