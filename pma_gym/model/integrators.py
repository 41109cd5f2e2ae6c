"""Fixed-step integrators, kept apart from the physics (as gym-electric-motor does)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

State = tuple[Any, ...]


def rk4_step(f: Callable[[State], State], y: State, dt: float) -> State:
    """One classical Runge-Kutta step of dy/dt = f(y) over a tuple of arrays."""
    k1 = f(y)
    k2 = f(tuple(a + 0.5 * dt * k for a, k in zip(y, k1, strict=False)))
    k3 = f(tuple(a + 0.5 * dt * k for a, k in zip(y, k2, strict=False)))
    k4 = f(tuple(a + dt * k for a, k in zip(y, k3, strict=False)))
    return tuple(
        a + dt / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
        for a, d1, d2, d3, d4 in zip(y, k1, k2, k3, k4, strict=False)
    )


def euler_step(f: Callable[[State], State], y: State, dt: float) -> State:
    """One explicit Euler step (for comparison only; RK4 is the default)."""
    return tuple(a + dt * k for a, k in zip(y, f(y), strict=False))


INTEGRATORS: dict[str, Callable[[Callable[[State], State], State, float], State]] = {
    "rk4": rk4_step,
    "euler": euler_step,
}
