"""Reference trajectories y_d(t) with three derivatives (the flatness controller needs y_d''').

A reference is in the plant's output units: metres for the length plant, radians for the joint
(the env maps an angle reference to length with the chain rule of docs/model.md 1.3). ``ref(t)`` returns
``(y, y1, y2, y3)``; ``t`` and the reference's own parameters broadcast, so one object can drive
a batch of plants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

Derivatives = tuple[Any, Any, Any, Any]


def _check_finite(owner: str, **values: Any) -> None:
    """ValueError naming ``owner.name`` unless every value is a finite number (or array of them)."""
    for name, value in values.items():
        arr = np.asarray(value)
        ok = arr.dtype.kind in "iuf" and arr.size > 0 and bool(np.all(np.isfinite(arr)))
        if not ok:
            raise ValueError(f"{owner}.{name} = {value!r} is not allowed; it must be a finite number")


class Reference:
    """Base class: ``__call__(t) -> (y, y', y'', y''')``."""

    def __call__(self, t: Any) -> Derivatives:  # pragma: no cover - interface
        raise NotImplementedError

    def bounds(self) -> tuple[float, float]:
        """(min, max) of y over all time, to check the reference lies in the working range."""
        raise NotImplementedError


@dataclass(frozen=True)
class Constant(Reference):
    """A set point held for all time."""

    value: Any

    def __post_init__(self) -> None:
        _check_finite("Constant", value=self.value)

    def __call__(self, t: Any) -> Derivatives:
        y = self.value + 0.0 * np.asarray(t)
        zero = np.zeros_like(y)
        return y, zero, zero, zero

    def bounds(self) -> tuple[float, float]:
        return float(np.min(self.value)), float(np.max(self.value))


@dataclass(frozen=True)
class Sinusoid(Reference):
    """y = offset + amplitude*sin(omega*t + phase)."""

    offset: Any
    amplitude: Any
    omega: Any = math.pi
    phase: Any = 0.0

    def __post_init__(self) -> None:
        _check_finite("Sinusoid", offset=self.offset, amplitude=self.amplitude, omega=self.omega,
                      phase=self.phase)

    def __call__(self, t: Any) -> Derivatives:
        a, w, arg = self.amplitude, self.omega, self.omega * np.asarray(t) + self.phase
        s, c = np.sin(arg), np.cos(arg)
        return self.offset + a * s, a * w * c, -a * w**2 * s, -a * w**3 * c

    def bounds(self) -> tuple[float, float]:
        a = np.abs(self.amplitude)
        return float(np.min(self.offset - a)), float(np.max(self.offset + a))


def _smoothstep7(x: Any) -> Derivatives:
    """Septic smoothstep on [0, 1] and its derivatives in x: C3-continuous at both ends."""
    x = np.clip(x, 0.0, 1.0)
    s = x**4 * (35 - 84 * x + 70 * x**2 - 20 * x**3)
    s1 = 140 * x**3 * (1 - x) ** 3
    s2 = 420 * x**2 * (1 - x) ** 2 * (1 - 2 * x)
    s3 = 840 * x * (1 - x) * (1 - 5 * x + 5 * x**2)
    return s, s1, s2, s3


@dataclass(frozen=True)
class SmoothStep(Reference):
    """A set-point change from ``start`` to ``end`` over ``[t0, t0 + duration]``, three times
    continuously differentiable (septic polynomial)."""

    start: Any
    end: Any
    t0: Any = 0.0
    duration: Any = 0.5

    def __post_init__(self) -> None:
        _check_finite("SmoothStep", start=self.start, end=self.end, t0=self.t0, duration=self.duration)
        if np.any(np.asarray(self.duration) <= 0):
            raise ValueError(f"SmoothStep.duration = {self.duration!r} s must be positive")

    def __call__(self, t: Any) -> Derivatives:
        d, T = np.asarray(self.end) - self.start, self.duration
        s, s1, s2, s3 = _smoothstep7((np.asarray(t) - self.t0) / T)
        return self.start + d * s, d * s1 / T, d * s2 / T**2, d * s3 / T**3

    def bounds(self) -> tuple[float, float]:
        lo = np.minimum(self.start, self.end)
        hi = np.maximum(self.start, self.end)
        return float(np.min(lo)), float(np.max(hi))


@dataclass(frozen=True)
class Sum(Reference):
    """Sum of references, e.g. a set point plus a chain of smooth steps."""

    parts: tuple[Reference, ...]

    def __call__(self, t: Any) -> Derivatives:
        out = [0.0, 0.0, 0.0, 0.0]
        for part in self.parts:
            out = [a + b for a, b in zip(out, part(t), strict=False)]
        return tuple(out)  # type: ignore[return-value]

    def bounds(self) -> tuple[float, float]:
        # conservative: offsets of all parts add up
        los, his = zip(*(p.bounds() for p in self.parts), strict=False)
        base = self.parts[0].bounds()
        return base[0] + sum(min(0.0, lo) for lo in los[1:]), base[1] + sum(max(0.0, hi) for hi in his[1:])


def check_sine_ranges(sine_amplitude: Any, sine_frequency: Any, prefix: str) -> None:
    """Raise ValueError (its message starts with ``prefix``) unless ``sine_amplitude`` is a
    (low, high) pair of fractions in [0, 0.5] and ``sine_frequency`` one of positive Hz."""
    for name, pair, lowest, highest, each in (
        ("sine_amplitude", sine_amplitude, 0.0, 0.5, "a fraction of high - low in [0, 0.5]"),
        ("sine_frequency", sine_frequency, 0.0, math.inf, "a positive frequency in Hz"),
    ):
        try:
            ok = len(pair) == 2 and all(np.ndim(v) == 0 and np.isfinite(v) for v in pair) \
                and lowest <= pair[0] <= pair[1] <= highest and (name == "sine_amplitude" or pair[0] > 0)
        except TypeError:
            ok = False
        if not ok:
            raise ValueError(
                f"{prefix}{name} = {pair!r} is not allowed; it must be a (low, high) pair, "
                f"low <= high, each {each}"
            )


def random_smooth(
    rng: np.random.Generator, low: float, high: float, duration: float, n_changes: int | None = None,
    sine_amplitude: tuple[float, float] = (0.0, 0.15), sine_frequency: tuple[float, float] = (0.25, 1.0),
) -> Reference:
    """A random reference for training: a random set point, smooth steps to new random set points
    at random times, and a random sinusoid; always within ``[low, high]``.

    ``sine_amplitude``: the sinusoid's amplitude range as fractions of ``high - low`` (at most
    0.5, where the set point is fixed at the middle); ``sine_frequency``: its range in Hz."""
    _check_finite("random_smooth", low=low, high=high, duration=duration)
    for name, value in (("low", low), ("high", high), ("duration", duration)):
        if np.ndim(value) != 0:
            raise ValueError(f"random_smooth.{name} = {value!r} is not allowed; it must be one number")
    if not low < high:
        raise ValueError(f"random_smooth needs low < high, got low={low!r}, high={high!r}")
    if not duration > 0:
        raise ValueError(f"random_smooth.duration = {duration!r} s is not allowed; it must be positive")
    if n_changes is not None and (
        isinstance(n_changes, bool) or not isinstance(n_changes, (int, np.integer)) or n_changes < 0
    ):
        raise ValueError(
            f"random_smooth.n_changes = {n_changes!r} is not allowed; it must be None or an integer >= 0"
        )
    check_sine_ranges(sine_amplitude, sine_frequency, "random_smooth.")
    u = rng.random((1, smooth_draws(n_changes)))
    return random_smooth_terms(u, low, high, duration, n_changes, sine_amplitude, sine_frequency).reference(0)


#: the most set-point changes ``random_smooth`` draws when ``n_changes`` is None (0, 1, 2 or 3)
MAX_CHANGES = 3


def smooth_draws(n_changes: int | None = None) -> int:
    """How many uniforms ``random_smooth_terms`` takes per reference."""
    return 5 + 3 * (MAX_CHANGES if n_changes is None else n_changes)


@dataclass(frozen=True)
class SmoothTerms:
    """A batch of ``random_smooth`` references as arrays, one row each: the set point ``level``
    (m,), the smooth steps ``steps`` (m, changes, 4: start, end, t0, duration; unused slots are
    the zero step (0, 0, 0, 1), ``active`` says which are used) and the sinusoid ``sine``
    (m, 4: offset, amplitude, omega, phase; all zero where there is none), within [low, high]."""

    level: np.ndarray
    steps: np.ndarray
    active: np.ndarray
    sine: np.ndarray
    low: float
    high: float

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Each row's ``bounds()``: [low, high] for a sum, the set point for a lone constant."""
        alone = ~self.active.any(axis=1) & (self.sine[:, 1] == 0)
        return np.where(alone, self.level, self.low), np.where(alone, self.level, self.high)

    def start(self) -> np.ndarray:
        """Each row's value at t = 0: the set point plus the sinusoid (no step starts before 0.5 s)."""
        return self.level + self.sine[:, 1] * np.sin(self.sine[:, 3])

    def reference(self, k: int) -> Reference:
        """Row ``k`` as a reference object (what ``random_smooth`` returns)."""
        parts: list[Reference] = [Constant(float(self.level[k]))]
        parts += [SmoothStep(*(float(v) for v in self.steps[k, j])) for j in np.flatnonzero(self.active[k])]
        if self.sine[k, 1] > 0:
            parts.append(Sinusoid(*(float(v) for v in self.sine[k])))
        return _Clamped(Sum(tuple(parts)), self.low, self.high) if len(parts) > 1 else parts[0]


def random_smooth_terms(
    u: np.ndarray, low: float, high: float, duration: float, n_changes: int | None = None,
    sine_amplitude: tuple[float, float] = (0.0, 0.15), sine_frequency: tuple[float, float] = (0.25, 1.0),
) -> SmoothTerms:
    """``random_smooth``'s references for a batch, from uniforms ``u`` in [0, 1) of shape
    (m, ``smooth_draws(n_changes)``), one row per reference; the arguments are not checked here
    (``random_smooth`` and the training samplers check them once).

    The set point is uniform in [low + amp, high - amp] with the sinusoid's amplitude ``amp``
    uniform in ``sine_amplitude`` times ``high - low``; 0..3 changes (uniform; or ``n_changes``),
    the next starting uniform in [t + 0.5, t + max(1, duration / changes)] after the end t of the
    last one (dropped from the first that starts at or after ``duration``), ramps uniform in
    [0.2, 1] s, new set points uniform as the first; the sinusoid's frequency uniform in
    ``sine_frequency`` Hz, its phase uniform in [0, 2 pi]."""
    u = np.asarray(u, dtype=float)
    m, span = u.shape[0], high - low
    amp = (sine_amplitude[0] + (sine_amplitude[1] - sine_amplitude[0]) * u[:, 0]) * span
    lo, hi = low + amp, high - amp
    level = lo + (hi - lo) * u[:, 1]
    n = np.floor((MAX_CHANGES + 1) * u[:, 2]) if n_changes is None else np.full(m, float(n_changes))
    slots = MAX_CHANGES if n_changes is None else n_changes
    steps = np.zeros((m, slots, 4))
    steps[:, :, 3] = 1.0
    active = np.zeros((m, slots), dtype=bool)
    gap = np.maximum(1.0, duration / np.maximum(n, 1)) - 0.5
    t, now, alive = np.zeros(m), level.copy(), np.ones(m, dtype=bool)
    for j in range(slots):
        start = t + 0.5 + gap * u[:, 3 + 3 * j]
        alive &= (j < n) & (start < duration)
        ramp = 0.2 + 0.8 * u[:, 4 + 3 * j]
        new = lo + (hi - lo) * u[:, 5 + 3 * j]
        steps[:, j, 1] = np.where(alive, new - now, 0.0)
        steps[:, j, 2] = np.where(alive, start, 0.0)
        steps[:, j, 3] = np.where(alive, ramp, 1.0)
        active[:, j] = alive
        now = np.where(alive, new, now)
        t = np.where(alive, start + ramp, t)
    k = 3 + 3 * slots
    omega = (2 * sine_frequency[0] + 2 * (sine_frequency[1] - sine_frequency[0]) * u[:, k]) * math.pi
    sine = np.stack([np.zeros(m), amp, omega, 2 * math.pi * u[:, k + 1]], axis=1)
    sine[amp <= 0] = 0.0
    return SmoothTerms(level, steps, active, sine, float(low), float(high))


@dataclass(frozen=True)
class _Clamped(Reference):
    """A sum whose running level is known to stay in [low, high] by construction."""

    inner: Reference
    low: float
    high: float

    def __call__(self, t: Any) -> Derivatives:
        return self.inner(t)

    def bounds(self) -> tuple[float, float]:
        return self.low, self.high
