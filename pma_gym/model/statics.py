"""Static analysis of a force law: where a load can be held with a pressure in [p0, ps].

The lengths (or joint angles) a muscle can hold at rest are those whose equilibrium pressure
p = p0 + (F_load - K z) / (dFm/dp) (thesis 4.48) lies between the ambient and the supply
pressure. Used by the documentation figures and to check a scenario against a force law.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.model.load import LOADS, joint_angle
from pma_gym.model.muscle import ForceLaw, resolve_force_law
from pma_gym.params import PMAParams
from pma_gym.plants import plant_of_load


def equilibrium_pressure(z: Any, params: PMAParams, load: str = "vertical",
                         force_law: str | ForceLaw = "thesis") -> Any:
    """Pressure holding length z at rest under ``load`` with ``force_law`` (thesis 4.48), Pa."""
    law = resolve_force_law(force_law)
    if load not in LOADS:
        raise ValueError(f"load = {load!r}; valid loads are {sorted(LOADS)}")
    return law.equilibrium_pressure(z, LOADS[load](z, params), params)


def holding_lengths(params: PMAParams, load: str = "vertical", force_law: str | ForceLaw = "thesis",
                    n: int = 20001) -> tuple[float, float] | None:
    """The lengths (m) in the law's range whose equilibrium pressure is in [p0, ps]: (lo, hi).

    Evaluated on ``n`` lengths across the law's range (and, for the joint, below z0); the
    ends are grid points, so they are within (range width)/(n - 1) of the exact ones. ``None``
    where no length can be held. ``params`` must be scalar.
    """
    law = resolve_force_law(force_law)
    kind = plant_of_load(load)
    lo, hi = (float(v) for v in law.lengths(params))
    hi = float(kind.top_length(hi, params))
    # a joint's load force is unbounded at z0, so that end is left out as the lower one is
    z = np.linspace(lo, hi, n)[1:-1] if kind.straightens else np.linspace(lo, hi, n)[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        p = equilibrium_pressure(z, params, load, law)
    ok = np.isfinite(p) & (p >= params.p0) & (p <= params.ps)
    if not np.any(ok):
        return None
    return float(z[ok].min()), float(z[ok].max())


def holding_angles(params: PMAParams, force_law: str | ForceLaw = "thesis",
                   n: int = 20001) -> tuple[float, float] | None:
    """Joint angles (rad) that can be held at rest with a pressure in [p0, ps] (4.42, 4.47, 4.48)."""
    zs = holding_lengths(params, "joint", force_law, n)
    if zs is None:
        return None
    a = joint_angle(np.array(zs), params)
    return float(a.min()), float(a.max())
