"""Batched ``info`` dicts in gymnasium's vector form: one array per key and a ``_key`` mask.

Pure functions over such dicts (nested dicts, as ``info["params"]``, recurse), used by the vector
env for partial resets and same-step autoreset.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _empty(n: int, like: np.ndarray) -> np.ndarray:
    """N rows of the kind of ``like``: None for object arrays, zeros otherwise."""
    if like.dtype == object:
        return np.full(n, None, dtype=object)
    return np.zeros((n, *like.shape[1:]), dtype=like.dtype)


def take_info(info: dict, ix: np.ndarray) -> dict:
    """Rows ``ix`` of every array of a batched info (masks included)."""
    return {key: take_info(val, ix) if isinstance(val, dict) else np.asarray(val)[ix]
            for key, val in info.items()}


def scatter_info(info: dict, ix: np.ndarray, n: int) -> dict:
    """A subset info (rows ``ix``, masks included) spread to ``n`` rows; other rows masked off."""
    out: dict[str, Any] = {}
    for key, val in info.items():
        if key.startswith("_") and key[1:] in info:
            continue
        if isinstance(val, dict):
            out[key] = scatter_info(val, ix, n)
        else:
            val = np.asarray(val)
            full = _empty(n, val)
            full[ix] = val
            out[key] = full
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
        if key in info:
            full = info[key].copy()
            mask = np.array(info["_" + key], dtype=bool)
        else:
            full, mask = _empty(n, val), np.zeros(n, dtype=bool)
        full[ix] = val
        mask[ix] = np.asarray(sub["_" + key], dtype=bool)
        out[key], out["_" + key] = full, mask
    if "termination_reason" in info and "termination_reason" not in sub:  # the reset envs run again
        tr = info["termination_reason"].copy()
        m = np.array(info["_termination_reason"], dtype=bool)
        tr[ix], m[ix] = None, False
        out["termination_reason"], out["_termination_reason"] = tr, m
    return out
