"""Batched ``info`` dicts in gymnasium's vector form: one array per key and a ``_key`` mask.

Pure functions over such dicts (nested dicts, as ``info["params"]``, recurse; a namedtuple of
arrays, as ``info["plant_params"]``, is taken field by field), used by the vector env for partial
resets and same-step autoreset.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _empty(n: int, like: np.ndarray) -> np.ndarray:
    """N rows of the kind of ``like``: None for object arrays, zeros otherwise."""
    if like.dtype == object:
        return np.full(n, None, dtype=object)
    return np.zeros((n, *like.shape[1:]), dtype=like.dtype)


def _is_fields(val: Any) -> bool:
    """Whether ``val`` is a namedtuple of per-row arrays (``info["plant_params"]``)."""
    return isinstance(val, tuple) and hasattr(val, "_fields")


def _rows(val: Any, ix: np.ndarray) -> Any:
    if isinstance(val, dict):
        return take_info(val, ix)
    if _is_fields(val):
        return type(val)(*(np.asarray(f)[ix] for f in val))
    return np.asarray(val)[ix]


def _spread(val: np.ndarray, ix: np.ndarray, n: int, base: np.ndarray | None = None) -> np.ndarray:
    """``val`` in the rows ``ix`` of n rows (a copy of ``base``, or empty rows)."""
    full = _empty(n, val) if base is None else base.copy()
    full[ix] = val
    return full


def _spread_fields(val: Any, ix: np.ndarray, n: int, base: Any = None) -> Any:
    """A namedtuple of arrays spread as ``_spread``, field by field (read-only, as the env's)."""
    bases = [None] * len(val) if base is None else [np.asarray(b) for b in base]
    fields = [_spread(np.asarray(f), ix, n, b) for f, b in zip(val, bases, strict=True)]
    for f in fields:
        f.flags.writeable = False
    return type(val)(*fields)


def take_info(info: dict, ix: np.ndarray) -> dict:
    """Rows ``ix`` of every array of a batched info (masks included)."""
    return {key: _rows(val, ix) for key, val in info.items()}


def scatter_info(info: dict, ix: np.ndarray, n: int) -> dict:
    """A subset info (rows ``ix``, masks included) spread to ``n`` rows; other rows masked off."""
    out: dict[str, Any] = {}
    for key, val in info.items():
        if key.startswith("_") and key[1:] in info:
            continue
        if isinstance(val, dict):
            out[key] = scatter_info(val, ix, n)
        elif _is_fields(val):
            out[key] = _spread_fields(val, ix, n)
        else:
            out[key] = _spread(np.asarray(val), ix, n)
        mask = np.zeros(n, dtype=bool)
        mask[ix] = np.asarray(info.get("_" + key, True), dtype=bool)
        out["_" + key] = mask
    return out


def merge_info(info: dict, sub: dict, ix: np.ndarray, n: int) -> dict:
    """Rows ``ix`` of ``info`` (``n`` rows) replaced by the subset info ``sub`` (the reset envs)."""
    out = dict(info)
    for key, val in sub.items():
        if key.startswith("_"):
            continue
        if isinstance(val, dict):
            merged = {k: v.copy() for k, v in info[key].items()}
            for k, v in val.items():
                merged[k][ix] = v
            out[key] = merged
            continue
        spread = _spread_fields if _is_fields(val) else _spread
        out[key] = spread(val, ix, n, info.get(key))
        mask = np.array(info["_" + key], dtype=bool) if key in info else np.zeros(n, dtype=bool)
        mask[ix] = np.asarray(sub["_" + key], dtype=bool)
        out["_" + key] = mask
    if "termination_reason" in info and "termination_reason" not in sub:  # the reset envs run again
        tr = info["termination_reason"].copy()
        m = np.array(info["_termination_reason"], dtype=bool)
        tr[ix], m[ix] = None, False
        out["termination_reason"], out["_termination_reason"] = tr, m
    return out
