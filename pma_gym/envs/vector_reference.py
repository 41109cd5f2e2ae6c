"""Evaluate N different reference trajectories at N times in a few array calls.

Each env's reference is flattened into its primitive terms (``Constant``, ``SmoothStep``,
``Sinusoid``; ``Sum`` and the clamped sums of ``random_smooth`` are unrolled). Terms of one
kind are stacked into ``(N, m)`` parameter arrays, padded with terms that are exactly zero, and
evaluated by the reference classes themselves (their parameters broadcast), so there is no second
copy of the reference formulas. The sum runs kind by kind in the order Constant, SmoothStep,
Sinusoid, which is the order of ``random_smooth`` and the thesis references; other orders agree
to rounding. References of any other class are evaluated one by one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.references import Constant, Reference, Sinusoid, SmoothStep, Sum, _Clamped

#: kind -> (fields, the parameters of a term that is exactly zero)
_KINDS: dict[type, tuple[tuple[str, ...], tuple[float, ...]]] = {
    Constant: (("value",), (0.0,)),
    SmoothStep: (("start", "end", "t0", "duration"), (0.0, 0.0, 0.0, 1.0)),
    Sinusoid: (("offset", "amplitude", "omega", "phase"), (0.0, 0.0, 0.0, 0.0)),
}


def flatten(ref: Reference) -> list[Reference] | None:
    """The primitive terms of a reference in summation order, or None if it has other parts."""
    if isinstance(ref, _Clamped):
        return flatten(ref.inner)
    if isinstance(ref, Sum):
        out: list[Reference] = []
        for part in ref.parts:
            terms = flatten(part)
            if terms is None:
                return None
            out += terms
        return out
    if type(ref) in _KINDS and all(np.ndim(getattr(ref, f)) == 0 for f in _KINDS[type(ref)][0]):
        return [ref]
    return None


class BatchedReference:
    """N references, one per env; ``__call__(t, ix)`` gives ``(len(ix), 4)`` values."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.refs: list[Reference | None] = [None] * n
        self.params: dict[type, np.ndarray] = {k: np.empty((len(f), n, 0)) for k, (f, _) in _KINDS.items()}
        self.other: set[int] = set()

    def set(self, i: int, ref: Reference) -> None:
        """Make env ``i`` follow ``ref``."""
        if self.refs[i] is ref:
            return
        self.refs[i] = ref
        terms = flatten(ref)
        if terms is None:
            self.other.add(i)
            terms = []
        else:
            self.other.discard(i)
        for kind, (fields, neutral) in _KINDS.items():
            mine = [t for t in terms if type(t) is kind]
            arr = self.params[kind]
            if len(mine) > arr.shape[2]:
                pad = np.empty((len(fields), self.n, len(mine) - arr.shape[2]))
                pad[:] = np.asarray(neutral)[:, None, None]
                arr = self.params[kind] = np.concatenate([arr, pad], axis=2)
            arr[:, i, :] = np.asarray(neutral)[:, None]
            for j, term in enumerate(mine):
                arr[:, i, j] = [float(getattr(term, f)) for f in fields]

    def __call__(self, t: np.ndarray, ix: Any = slice(None)) -> np.ndarray:
        """References of envs ``ix`` at their times ``t`` (same length): array (len, 4)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((4, t.shape[0]))
        tc = t[:, None]
        for kind, (fields, _) in _KINDS.items():
            arr = self.params[kind]
            if arr.shape[2] == 0:
                continue
            sub = arr[:, ix, :]
            vals = kind(**dict(zip(fields, sub, strict=True)))(tc)
            for d in range(4):
                v = np.broadcast_to(vals[d], sub.shape[1:])
                for j in range(sub.shape[2]):
                    out[d] += v[:, j]
        if self.other:
            pos = np.arange(self.n)[ix]
            for row, i in enumerate(pos):
                if int(i) in self.other:
                    out[:, row] = [float(v) for v in self.refs[int(i)](float(t[row]))]
        return out.T
