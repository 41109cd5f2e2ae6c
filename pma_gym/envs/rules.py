"""The rules of an episode step, written once as array code: what follows the integrator step.

Shaped like Gymnasium's functional env (``gymnasium.functional.FuncEnv``): the ``transition`` is
the plant's integrator step (``pma_gym.model.plant``); the rules hold the rest of a step —
``outcome`` (termination, stick, acceleration, output), ``observation``, ``reward`` — and
``after_transition``, which composes them. Every function works on arrays of any common batch
shape and, unchanged, on floats: the plant's functions and the array namespace ``xp`` (numpy,
numpy for floats, or the scalar stand-in numba compiles) are arguments of ``make_rules``, which
returns the rules as closures over them; ``pma_gym.envs.backend`` makes them for numpy and for
numba, for the single env, the batched env and the controllers alike. So they use only
``xp.where``-style selects, no branch on values.

``observation`` and ``reward`` need no plant: this module's ``observation`` and ``reward`` are
those of numpy, e.g. ``make_rules(np, **plant).outcome(...)`` and ``rules.reward(...)`` run as
written.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any

import numpy as np

from pma_gym.model.friction import karnopp_stuck
from pma_gym.model.plant import net_force, slip_acceleration
from pma_gym.plants import PlantKind

#: termination reason of each code; 0 = the episode runs on
REASONS: tuple[str | None, ...] = (
    None, "non_finite_state", "length_below_min", "joint_straight", "length_above_max",
)
RUNNING, NON_FINITE, BELOW_MIN, JOINT_STRAIGHT, ABOVE_MAX = range(5)

#: a step that diverges from a state this close in time to a limit at its velocity [s] (ten plant
#: steps of 1 ms) ran into that limit: an integrator stage past it found the load force undefined
REACH = 0.01

# Observation scaling: (centre, half-range) of each entry; the output's is per plant kind
# (``pma_gym.plants``). The working range and the thesis references land in about [-1, 1].
P_CENTRE, P_SPAN = 3.0e5, 2.0e5  # Pa
OBS_BOUND = 10.0
OBS_NAMES = PlantKind.obs_names  # the observation entries of one muscle, in order




def as_written(fn: Callable) -> Callable:
    """The identity: the rules run as the Python functions they are (numpy, or floats)."""
    return fn


def make_scoring(xp: Any, jit: Callable[[Callable], Any] = as_written) -> tuple[Any, Any, Any]:
    """``(bound, observation, reward)`` on the array namespace ``xp``, each passed through ``jit``
    (numba's compile for the kernels): the rules that need no plant."""

    @jit
    def bound(v: Any) -> Any:
        """Into the observation Box [-OBS_BOUND, OBS_BOUND]; NaN -> 0."""
        return xp.clip(xp.where(v != v, 0.0, v), -OBS_BOUND, OBS_BOUND)

    @jit
    def observation(
        p: Any, y: Any, ydot: Any, error: Any, r0: Any, r1: Any, r2: Any, r3: Any, u: Any, scale: tuple,
        u_max: float,
    ) -> tuple:
        """The observation entries (``OBS_NAMES``) before the cast to float32, scaled and bounded.

        ``scale`` = (y centre, y span, y', y'', y''', error) of the plant kind (``pma_gym.plants``).
        """
        c, span, s1, s2, s3, se = scale
        return (
            bound((p - P_CENTRE) / P_SPAN), bound((y - c) / span), bound(ydot / s1), bound(error / se),
            bound((r0 - c) / span), bound(r1 / s1), bound(r2 / s2), bound(r3 / s3), bound(u / u_max),
        )

    @jit
    def reward(
        error: Any, u: Any, u_prev: Any, terminated: Any, steps_left: Any, scale: tuple, u_max: float,
        weights: tuple, penalty: float,
    ) -> Any:
        """-(w_e*(e/e_scale)^2 + w_u*(U/u_max)^2 + w_du*((U - U_prev)/u_max)^2 + w_a*|e|/e_scale), and
        on termination the penalty once per control step left, so that ending early never pays.

        The absolute-error term (``w_a``, default 0) keeps a pull toward the set point where the
        squared one has faded: at 1 % of ``e_scale`` the square is 100 times smaller than |e|."""
        w_e, w_u, w_du, w_a = weights
        err = error / scale[5]
        r = -(w_e * err**2 + w_u * (u / u_max) ** 2 + w_du * ((u - u_prev) / u_max) ** 2 + w_a * xp.abs(err))
        return xp.where(terminated, r - penalty * steps_left, r)

    return bound, observation, reward


_, observation, reward = make_scoring(np)


def make_rules(
    xp: Any, *, load_force: Callable, muscle_force: Callable, lengths: Callable, output: Callable,
    output_rate: Callable, straightens: bool, net_force: Callable = net_force,
    slip_acceleration: Callable = slip_acceleration, stick_test: Callable = karnopp_stuck,
    jit: Callable[[Callable], Any] = as_written,
) -> types.SimpleNamespace:
    """The rules of a step for one plant, on the array namespace ``xp``: ``range_code``,
    ``outcome``, ``observation``, ``reward`` and ``after_transition``, each passed through ``jit``.

    The plant's functions: its kind's ``load_force(z, params)``, ``output(z, params)``,
    ``output_rate(z, zdot, params)`` and ``straightens`` (``pma_gym.plants``), the force law's
    ``muscle_force(p, z, params)`` and ``lengths(params)``, and the model's ``net_force``,
    ``slip_acceleration`` and Karnopp ``stick_test`` (``pma_gym.model``), all for ``xp``'s kind of
    number (compiled ones for numba).
    """
    _, observation, reward = make_scoring(xp, jit)

    @jit
    def range_code(z: Any, par: Any) -> Any:
        """Termination code of a length past the force law's working range (0 inside it, and for NaN)."""
        lo, hi = lengths(par)
        code = xp.where(z >= hi, ABOVE_MAX, RUNNING)
        if straightens:
            code = xp.where(z >= par.z0, JOINT_STRAIGHT, code)
        return xp.where(z <= lo, BELOW_MIN, code)

    @jit
    def outcome(
        p: Any, z: Any, zdot: Any, p_before: Any, z_before: Any, zdot_before: Any, par: Any, karnopp: Any,
        at_reset: Any,
    ) -> tuple[Any, Any, Any, Any, Any, Any, Any, Any]:
        """The state after a step as the env reports it: (code, stuck, p, z, zdot, zddot, y, ydot).

        * A plant ``at_reset`` (just reset, as the batched env's autoreset does) keeps the state it
          was reset to, whatever the integrator made of it.
        * Termination: a finite length past the working range names the cause; a step whose length
          diverged from a state that would reach a limit within ``REACH`` at its velocity names that
          limit (a Runge-Kutta stage past it, where the load force is undefined); else a non-finite
          state ends the episode. Never at a reset (``at_reset``).
        * A step that diverged keeps, entry by entry, the values from before the step (never NaN).
        * Stick (Karnopp, where ``karnopp``): the load is held, the velocity reported as zero, and
          the acceleration is the plant's own, zero in stick (what the thesis controller measures).
        * Past the range the load force may be undefined: acceleration and output are kept finite,
          the joint's output taken at min(z, z0).
        """
        p = xp.where(at_reset, p_before, p)
        z = xp.where(at_reset, z_before, z)
        zdot = xp.where(at_reset, zdot_before, zdot)
        finite = xp.isfinite(p) & xp.isfinite(z) & xp.isfinite(zdot)
        z_finite = xp.isfinite(z)
        code = range_code(z, par)
        code = xp.where((code == RUNNING) & ~finite, NON_FINITE, code)
        code = xp.where(at_reset, RUNNING, code)
        diverged = ~finite & (code != RUNNING)
        p = xp.where(xp.isfinite(p), p, p_before)
        z = xp.where(xp.isfinite(z), z, z_before)
        zdot = xp.where(xp.isfinite(zdot), zdot, zdot_before)
        rc = range_code(z, par)
        code = xp.where(diverged & (rc != RUNNING), rc, code)
        ahead = range_code(z_before + zdot_before * REACH, par)  # the limit the load was running into
        code = xp.where((code == NON_FINITE) & ~z_finite & (ahead != RUNNING), ahead, code)
        f_net = net_force(load_force(z, par), muscle_force(p, z, par), z, par)
        slip = ~(stick_test(zdot, f_net, par) & karnopp)
        stuck = ~slip & (code == RUNNING)
        zdot = xp.where(stuck & ~at_reset, 0.0, zdot)
        zddot = xp.where(slip & (code != NON_FINITE), slip_acceleration(f_net, zdot, par), 0.0)
        ended = code != RUNNING
        zddot = xp.where(ended & ~xp.isfinite(zddot), 0.0, zddot)
        zz = xp.where(ended, xp.minimum(z, par.z0), z) if straightens else z
        y = output(zz, par)
        ydot = output_rate(zz, zdot, par)
        y = xp.where(ended, xp.nan_to_num(y), y)
        ydot = xp.where(ended, xp.nan_to_num(ydot), ydot)
        return code, stuck, p, z, zdot, zddot, y, ydot

    @jit
    def after_transition(
        p: Any, z: Any, zdot: Any, p_before: Any, z_before: Any, zdot_before: Any, par: Any, karnopp: Any,
        at_reset: Any, k: Any, n_steps: Any, r0: Any, r1: Any, r2: Any, r3: Any, u: Any, u_prev: Any,
        scale: tuple, u_max: float, weights: tuple, penalty: float,
    ) -> tuple:
        """Everything of a step after the integrator: ``outcome``, the tracking error, observation,
        reward, terminated and truncated.

        ``k`` is the step count after the step and ``n_steps`` the episode's length; ``r0..r3`` the
        reference at the new time in output units. A plant that is ``at_reset`` (it was just reset,
        as the batched env's autoreset does) gets reward 0 and neither flag. Returns (code, stuck, p,
        z, zdot, zddot, y, error, reward, terminated, truncated, obs) with ``obs`` the tuple of
        entries; ``error`` is finite (0 where y - r0 is not), the observation gets y - r0 as it is.
        """
        code, stuck, p, z, zdot, zddot, y, ydot = outcome(p, z, zdot, p_before, z_before, zdot_before, par,
                                                          karnopp, at_reset)
        e = y - r0
        error = xp.where(xp.isfinite(e), e, 0.0)
        ended = code != RUNNING
        r = reward(error, u, u_prev, ended, n_steps - k + 1, scale, u_max, weights, penalty)
        obs = observation(p, y, ydot, e, r0, r1, r2, r3, u, scale, u_max)
        terminated = ended & ~at_reset
        truncated = ~(at_reset | ended) & (k >= n_steps)
        r = xp.where(at_reset, 0.0, r)
        return code, stuck, p, z, zdot, zddot, y, error, r, terminated, truncated, obs

    return types.SimpleNamespace(range_code=range_code, outcome=outcome, observation=observation,
                                 reward=reward, after_transition=after_transition)
