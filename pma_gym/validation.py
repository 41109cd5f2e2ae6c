"""The checks of arguments shared by the model, envs, controllers and commands: numbers, positive
and non-negative values, choices among names, control periods; and ``resolve``, a swappable part
(a name of a registry or the part itself)."""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any

import numpy as np


def resolve(value: Any, registry: Mapping[str, Any] | Collection[str], accept: Any, message: str,
            make: Callable[[Any], Any] | None = None, names: Sequence[str] | None = None,
            wrong_type: str | None = None) -> Any:
    """A swappable part given by name, by class or as the part itself.

    ``value`` passes through where ``accept`` takes it (an ``isinstance`` class or tuple of them, or a
    predicate such as ``callable``); a name of ``registry`` gives its entry (a collection of names:
    the name), through ``make`` where given (a factory called with the entry). Anything else is a
    ValueError: ``message`` with ``{value}`` and ``{names}`` (the valid names, sorted unless ``names``
    gives their order) filled in; ``wrong_type``, where given, is the message for a value that is
    neither a string nor accepted.
    """
    if isinstance(value, accept) if isinstance(accept, (type, tuple)) else accept(value):
        return value
    if isinstance(value, str) and value in registry:
        entry = registry[value] if isinstance(registry, Mapping) else value
        return entry if make is None else make(entry)
    text = wrong_type if wrong_type is not None and not isinstance(value, str) else message
    raise ValueError(text.format(value=value, names=sorted(registry) if names is None else list(names)))


def is_number(value: Any) -> bool:
    """Whether ``value`` is a real number (a Python or numpy int or float, not a bool, not NaN)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool) \
        and value == value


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


def check_nonnegative(name: str, value: Any, integer: bool = False, note: str = "") -> Any:
    """``value`` if it is a finite number >= 0 (an integer with ``integer``), else a ValueError
    naming the argument, the value and what is allowed (``note`` follows that, e.g. a unit)."""
    kinds = (int, np.integer) if integer else (int, float, np.number)
    if isinstance(value, bool) or not isinstance(value, kinds) or not (math.isfinite(value) and value >= 0):
        allowed = "an integer >= 0" if integer else "a finite number >= 0"
        raise ValueError(f"{name} = {value!r} is not allowed; it must be {allowed}{note}")
    return int(value) if integer else float(value)


def check_choice(name: str, value: Any, allowed: Sequence[Any]) -> Any:
    """``value`` if it is one of ``allowed``, else a ValueError naming them."""
    if value not in allowed:
        raise ValueError(f"{name} = {value!r} is not allowed; valid values are {list(allowed)}")
    return value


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
