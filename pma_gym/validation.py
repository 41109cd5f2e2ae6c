"""The checks for positive arguments and control periods shared by envs, controllers and commands."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def check_positive(name: str, value: Any, integer: bool = False, allow_none: bool = False) -> Any:
    """``value`` if it is a positive finite number (an integer with ``integer``; None where allowed).

    Raises ValueError naming the argument, the value given and what is allowed; bools are refused.
    """
    if value is None and allow_none:
        return None
    ok = isinstance(value, (int, np.integer)) if integer else isinstance(value, (int, float, np.number))
    if not ok or isinstance(value, bool) or not np.isfinite(value) or value <= 0:
        allowed = ("a positive integer" if integer else "a positive finite number") + (
            " or None" if allow_none else "")
        raise ValueError(f"{name} = {value!r} is not allowed; it must be {allowed}")
    return int(value) if integer else float(value)


def hold_count(period: float, dt: float) -> int | None:
    """How many steps of ``dt`` make up ``period`` (a control period held over several env or
    integration steps), or None unless ``period`` is a positive whole multiple of ``dt`` (to 1e-9 s)."""
    steps = period / dt
    if not math.isfinite(steps):
        return None
    hold = int(round(steps))
    return hold if hold >= 1 and abs(hold * dt - period) <= 1e-9 else None


def steps_per_period(name: str, period: Any, dt: float) -> int:
    """``hold_count(period, dt)``, or a ValueError naming the argument where there is none."""
    period = check_positive(name, period)
    hold = hold_count(period, dt)
    if hold is None:
        raise ValueError(
            f"{name} = {period!r} s is not allowed; it must be a positive multiple of the {dt:g} s step"
        )
    return hold
