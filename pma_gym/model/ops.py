"""The few array functions whose meaning in compiled code is not numpy's: the model's primitives.

The model's functions (``pma_gym.model``) and the step's rules are numpy code over any batch
shape. numba compiles them for one plant, as floats, where most numpy calls (``np.abs``,
``np.sign``, ``np.maximum``, ``np.sin``, ...) mean what they mean on arrays. The idioms here do
not: numba's ``np.where`` and ``np.clip`` return arrays, ``np.ones_like``, ``np.zeros`` of a
shape and ``np.nan_to_num`` need or make one, and numba's ``np.power``, ``np.sqrt`` and
``np.arccos`` call the C library one element at a time, which keeps a loop over plants from
running as SIMD code. So the model calls them through this module: here each is numpy's
function, and ``pma_gym.model.fast`` registers its meaning for one plant with numba once
(``a if cond else b`` for ``where``; ``fast_math``'s vectorisable ``power``, ``sqrt``,
``arccos``).

``abs``, ``isfinite`` and ``minimum`` are numpy's own, which numba compiles for floats as they
are; they are here so that this module is the whole array namespace of the step's rules
(``pma_gym.envs.rules.make_rules``'s ``xp``) in compiled code.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["abs", "arccos", "clip", "false_like", "isfinite", "minimum", "nan_to_num", "ones_like", "power",
           "sqrt", "where"]

abs = np.abs  # noqa: A001 - the array namespace's name
isfinite = np.isfinite
minimum = np.minimum


def where(cond: Any, a: Any, b: Any) -> Any:
    """``np.where(cond, a, b)``; on one plant ``a if cond else b`` (a select, not a branch)."""
    return np.where(cond, a, b)


def clip(x: Any, lo: Any, hi: Any) -> Any:
    """``np.clip(x, lo, hi)``; on one plant ``min(max(x, lo), hi)``, numpy's order."""
    return np.clip(x, lo, hi)


def ones_like(x: Any) -> Any:
    """``np.ones_like(x)``; on one plant the float 1.0."""
    return np.ones_like(x)


def false_like(x: Any) -> Any:
    """``np.zeros(np.shape(x), dtype=bool)``; on one plant the bool False."""
    return np.zeros(np.shape(x), dtype=bool)


def nan_to_num(x: Any) -> Any:
    """``np.nan_to_num(x)``: NaN -> 0, +-inf -> the largest finite float of that sign."""
    return np.nan_to_num(x)


def power(x: Any, a: Any) -> Any:
    """``np.power(x, a)``; on one plant ``fast_math.power`` (within 2 ulp of numpy's, vectorisable)."""
    return np.power(x, a)


def sqrt(x: Any) -> Any:
    """``np.sqrt(x)``; on one plant LLVM's sqrt instruction (correctly rounded, as numpy's)."""
    return np.sqrt(x)


def arccos(x: Any) -> Any:
    """``np.arccos(x)``; on one plant ``fast_math.arccos`` (fdlibm's, vectorisable)."""
    return np.arccos(x)
