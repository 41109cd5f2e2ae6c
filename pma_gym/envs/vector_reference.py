"""Evaluate N different reference trajectories at N times in a few array calls.

Each env's reference is flattened into its primitive terms (``Constant``, ``SmoothStep``,
``Sinusoid``; ``Sum`` and the clamped sums of ``random_smooth`` are unrolled). Terms of one
kind are stacked into ``(N, m)`` parameter arrays, padded with terms that are exactly zero, and
evaluated by the reference classes themselves (their parameters broadcast), so there is no second
copy of the reference formulas. The sum runs kind by kind in the order Constant, SmoothStep,
Sinusoid, which is the order of ``random_smooth`` and the thesis references; other orders agree
to rounding. References of any other class are evaluated one by one.

The terms of a kind are summed left to right after the constants, as ``Sum`` does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.references import Constant, Reference, Sinusoid, SmoothStep, SmoothTerms, Sum, _Clamped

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


def _unchecked(kind: type, fields: dict[str, np.ndarray]) -> Reference:
    """A reference of ``kind`` with array ``fields``, not checked again: they are the terms of
    references checked when they were made (or drawn from a sampler's checked ranges)."""
    ref = object.__new__(kind)
    for name, value in fields.items():
        object.__setattr__(ref, name, value)
    return ref


class BatchedReference:
    """N references, one per env; ``__call__(t)`` gives their values as a ``(4, N)`` array.

    Constant terms are summed once when an env's reference is set; the time-dependent kinds are
    evaluated each call on the envs that have them (``dynamic``), through batched reference
    objects built once per change.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.refs: list[Reference | None] = [None] * n
        self.params: dict[type, np.ndarray] = {k: np.empty((len(f), n, 0)) for k, (f, _) in _KINDS.items()}
        self.const = np.zeros((4, n))
        self.other: set[int] = set()
        self.version = 0  # bumped whenever a reference changes
        self._built = -1
        self._batched: list[tuple[np.ndarray, Reference, int]] = []
        self.dynamic = np.zeros(0, dtype=np.int64)

    def _room(self, kind: type, m: int) -> np.ndarray:
        """The parameters of ``kind``, (fields, N, terms) with room for ``m`` terms per env (more
        are padded with terms that are exactly zero)."""
        fields, neutral = _KINDS[kind]
        arr = self.params[kind]
        if m > arr.shape[2]:
            pad = np.empty((len(fields), self.n, m - arr.shape[2]))
            pad[:] = np.asarray(neutral)[:, None, None]
            arr = self.params[kind] = np.concatenate([arr, pad], axis=2)
        return arr

    def set(self, i: int, ref: Reference) -> None:
        """Make env ``i`` follow ``ref``."""
        if self.refs[i] is ref:
            return
        self.refs[i] = ref
        self.version += 1
        terms = flatten(ref)
        if terms is None:
            self.other.add(i)
            terms = []
        else:
            self.other.discard(i)
        for kind, (fields, neutral) in _KINDS.items():
            mine = [t for t in terms if type(t) is kind]
            arr = self._room(kind, len(mine))
            arr[:, i, :] = np.asarray(neutral)[:, None]
            for j, term in enumerate(mine):
                arr[:, i, j] = [float(getattr(term, f)) for f in fields]
        level = 0.0
        for term in terms:
            if type(term) is Constant:
                level = level + float(term.value)  # Constant(v)(t) = v + 0*t = v, summed in order
        self.const[:, i] = (level, 0.0, 0.0, 0.0)

    def set_terms(self, ix: np.ndarray, terms: SmoothTerms) -> None:
        """Make envs ``ix`` follow the rows of a batch of ``random_smooth`` references (arrays; the
        terms in the order of ``flatten`` of ``terms.reference(k)``, so both evaluate alike)."""
        self.version += 1
        for i in ix:
            self.refs[i] = None
            self.other.discard(int(i))
        zero_sine = np.zeros((len(ix), 0, 4))
        sine = terms.sine[:, None, :] if terms.sine[:, 1].any() else zero_sine
        for kind, rows in ((Constant, terms.level[:, None, None]), (SmoothStep, terms.steps),
                           (Sinusoid, sine)):
            arr = self._room(kind, rows.shape[1])
            arr[:, ix, :] = np.asarray(_KINDS[kind][1])[:, None, None]
            arr[:, ix, :rows.shape[1]] = np.moveaxis(rows, 2, 0)
        self.const[:, ix] = 0.0
        self.const[0, ix] = terms.level

    def _build(self) -> None:
        self._batched = []
        dyn = np.zeros(self.n, dtype=bool)
        for kind, (fields, neutral) in _KINDS.items():
            arr = self.params[kind]
            if kind is Constant or arr.shape[2] == 0:
                continue
            has = np.any(arr != np.asarray(neutral)[:, None, None], axis=(0, 2))
            rows = np.flatnonzero(has)
            if rows.size:
                sub = arr[:, rows, :]
                batched = _unchecked(kind, dict(zip(fields, sub, strict=True)))
                self._batched.append((rows, batched, sub.shape[2]))
                dyn[rows] = True
        dyn[list(self.other)] = True
        self.dynamic = np.flatnonzero(dyn)
        self._built = self.version

    def grid(self, i: int, t: np.ndarray) -> np.ndarray:
        """Env ``i``'s reference at the times ``t`` (a time grid, (m,)): array (4, m), each value
        as ``__call__`` gives it at that time (the single env's reference, a chunk at a time)."""
        if self._built != self.version:
            self._build()
        if i in self.other:
            return np.stack(np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in self.refs[i](t))))
        out = np.repeat(self.const[:, i:i + 1], t.size, axis=1)
        for env_rows, batched, m in self._batched:
            j = np.flatnonzero(env_rows == i)
            if j.size:
                fields = _KINDS[type(batched)][0]
                one = _unchecked(type(batched), {f: getattr(batched, f)[j] for f in fields})
                self._add(out, slice(None), one(t[:, None]), t.size, m)
        return out

    @staticmethod
    def _add(out: np.ndarray, col: Any, vals: tuple, size: int, m: int) -> None:
        """Add the m terms ``vals`` (each derivative (size, m) or broadcast to it) to ``out[:, col]``,
        left to right, as ``Sum`` does."""
        for d in range(4):
            v = vals[d] if np.shape(vals[d]) == (size, m) else np.broadcast_to(vals[d], (size, m))
            acc = out[d, col]
            for j in range(m):
                acc = acc + v[:, j]
            out[d, col] = acc

    def __call__(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """References of all envs at their times ``t`` (shape (N,)): array (4, N); with ``rows``
        only those envs' (4, len(rows)), each value as the full call gives it."""
        if self._built != self.version:
            self._build()
        if rows is None:
            out, where = self.const.copy(), None
        else:
            out, where = self.const[:, rows].copy(), np.full(self.n, -1)
            where[rows] = np.arange(len(rows))
        for env_rows, batched, m in self._batched:
            col = env_rows
            if where is not None:  # the terms of the asked rows alone
                col = where[env_rows]
                keep = col >= 0
                if not keep.any():
                    continue
                env_rows, col = env_rows[keep], col[keep]
                fields = _KINDS[type(batched)][0]
                batched = _unchecked(type(batched), {f: getattr(batched, f)[keep] for f in fields})
            self._add(out, col, batched(t[env_rows, None]), env_rows.size, m)
        for i in self.other:
            k = i if where is None else where[i]
            if k >= 0:
                out[:, k] = [float(v) for v in self.refs[i](float(t[i]))]
        return out
