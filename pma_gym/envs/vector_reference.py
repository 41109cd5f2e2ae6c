"""Evaluate N different reference trajectories at N times in a few array calls.

Each env's reference is flattened into its primitive terms (``Constant``, ``SmoothStep``,
``Sinusoid``; ``Sum`` and the clamped sums of ``random_smooth`` are unrolled). Terms of one
kind are stacked into ``(N, m)`` parameter arrays, padded with terms that are exactly zero, and
evaluated by the reference classes themselves (their parameters broadcast), so there is no second
copy of the reference formulas. The sum runs kind by kind in the order Constant, SmoothStep,
Sinusoid, which is the order of ``random_smooth`` and the thesis references; other orders agree
to rounding. References of any other class are evaluated one by one.

The terms of a kind are summed left to right after the constants, as ``Sum`` does. A smooth
step before its start (or one whose end is its start) is flat, exactly its start with zero
derivatives, so rows whose steps are all flat add their starts without evaluating them: short
training episodes end before their first step begins.
"""

from __future__ import annotations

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
        self._batched: list[tuple[type, np.ndarray, np.ndarray]] = []  # kind, env rows, their terms
        self.dynamic = np.zeros(0, dtype=np.int64)
        #: kind -> whether each env has a term of it that is not exactly zero
        self._has = {k: np.zeros(n, dtype=bool) for k in _KINDS}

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
            self._has[kind][i] = np.any(arr[:, i, :] != np.asarray(neutral)[:, None])
        level = 0.0
        for term in terms:
            if type(term) is Constant:
                level = level + float(term.value)  # Constant(v)(t) = v + 0*t = v, summed in order
        self.const[:, i] = (level, 0.0, 0.0, 0.0)

    def set_terms(self, ix: np.ndarray, terms: SmoothTerms) -> None:
        """Make envs ``ix`` follow the rows of a batch of ``random_smooth`` references (arrays; the
        terms in the order of ``flatten`` of ``terms.reference(k)``, so both evaluate alike)."""
        self.version += 1
        refs = self.refs
        for i in ix.tolist():
            refs[i] = None
        if self.other:
            self.other.difference_update(ix.tolist())
        has_sine = terms.sine[:, 1] != 0  # the unused steps and sinusoids are exactly zero terms
        sine = terms.sine[:, None, :] if has_sine.any() else None
        steps_has = terms.active.any(axis=1)
        for kind, rows, has in ((SmoothStep, terms.steps, steps_has), (Sinusoid, sine, has_sine)):
            width = 0 if rows is None else rows.shape[1]
            arr = self._room(kind, width)
            if width < arr.shape[2]:
                arr[:, ix, width:] = np.asarray(_KINDS[kind][1])[:, None, None]
            if width:
                arr[:, ix, :width] = rows.transpose(2, 0, 1)
            self._has[kind][ix] = has
        const = self._room(Constant, 1)  # the set point is the lone constant term
        const[:, ix, 1:] = 0.0
        const[0, ix, 0] = terms.level
        self.const[:, ix] = 0.0
        self.const[0, ix] = terms.level

    def _build(self) -> None:
        self._batched = []
        dyn = np.zeros(self.n, dtype=bool)
        for kind, arr in self.params.items():
            if kind is Constant or arr.shape[2] == 0:
                continue
            has = self._has[kind]
            rows = np.flatnonzero(has)
            if rows.size:
                self._batched.append((kind, rows, arr if rows.size == self.n else arr[:, rows, :]))
                dyn |= has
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
        for kind, _, _ in self._batched:
            if self._has[kind][i]:  # row i's terms, once per time of the grid
                terms = np.repeat(self.params[kind][:, i:i + 1], t.size, axis=1)
                _add_terms(out, np.arange(t.size), kind, terms, t[:, None])
        return out

    def __call__(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """References of all envs at their times ``t`` (shape (N,)): array (4, N); with ``rows``
        only those envs' (4, len(rows)), each value as the full call gives it."""
        if self._built != self.version:
            self._build()
        out = self.const.copy() if rows is None else self.const[:, rows]
        for kind, env_rows, terms in self._batched:
            col = env_rows
            if rows is not None:  # the asked rows' terms (exactly zero where a row has none)
                if not self._has[kind][rows].any():
                    continue
                env_rows, col, terms = rows, np.arange(len(rows)), self.params[kind][:, rows]
            _add_terms(out, col, kind, terms, t[env_rows, None])
        if self.other:
            where = None
            if rows is not None:
                where = np.full(self.n, -1)
                where[rows] = np.arange(len(rows))
            for i in self.other:
                k = i if where is None else where[i]
                if k >= 0:
                    out[:, k] = [float(v) for v in self.refs[i](float(t[i]))]
        return out


def _add_terms(out: np.ndarray, col: np.ndarray, kind: type, terms: np.ndarray, t: np.ndarray) -> None:
    """Add to the columns ``col`` of ``out`` (4, ...) the terms of ``kind`` with parameters
    ``terms`` (fields, rows, m) at the rows' times ``t`` (rows, 1), term by term left to right."""
    if kind is SmoothStep:  # before its start (or with end = start) a step is flat: exactly
        going = np.any((t > terms[2]) & (terms[1] != terms[0]), axis=1)  # start, derivatives zero
        if not going.all():
            starts = terms[0, ~going]
            if starts.any():  # (adding 0.0 to the level changes nothing: the drawn steps start at 0)
                idle = col[~going]
                level = out[0, idle]
                for start in starts.T:
                    level = level + start
                out[0, idle] = level
            col, terms, t = col[going], terms[:, going], t[going]
            if not col.size:
                return
    vals = _unchecked(kind, dict(zip(_KINDS[kind][0], terms, strict=True)))(t)
    shape = terms.shape[1:]
    vals = np.stack(vals if all(np.shape(v) == shape for v in vals) else np.broadcast_arrays(*vals))
    acc = out[:, col]
    for j in range(shape[1]):
        acc = acc + vals[:, :, j]
    out[:, col] = acc

