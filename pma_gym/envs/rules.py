"""The rules of an episode step, written once as array code: what follows the integrator step.

Shaped like Gymnasium's functional env (``gymnasium.functional.FuncEnv``): the ``transition`` is
the plant's integrator step (``pma_gym.model.plant``); this module holds the rest of a step —
``outcome`` (termination, stick, acceleration, output), ``observation``, ``reward`` — and
``after_transition``, which composes them. Every function works on arrays of any common batch
shape and, unchanged, on floats: ``pma_gym.envs.backend`` runs them on numpy arrays or compiles
them with numba (as ``pma_gym.model.fast`` compiles the model), for the single env, the batched
env and the controllers alike. So they use only ``np.where``-style selects, no branch on values.

Per plant, ``backend.bind_rules`` sets the module-level names below: ``load_force`` (the load
model), ``muscle_force`` and ``lengths`` (the force law and the lengths it is used on),
``output`` / ``output_rate`` (the output map y(z), y'(z, z')) and ``STRAIGHTENS``, all from the
plant kind (``pma_gym.plants``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.model.friction import karnopp_stuck
from pma_gym.model.plant import net_force, slip_acceleration

# bound per plant by ``backend.bind_rules`` (``STRAIGHTENS`` is a compile-time constant for numba)
load_force: Any = None
muscle_force: Any = None
lengths: Any = None
output: Any = None
output_rate: Any = None
STRAIGHTENS = False  # PlantKind.straightens: the range ends at z0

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
OBS_NAMES = (
    "pressure", "output", "output_rate", "error", "ref", "ref_d1", "ref_d2", "ref_d3", "last_action",
)


def range_code(z: Any, par: Any) -> Any:
    """Termination code of a length past the force law's working range (0 inside it, and for NaN)."""
    lo, hi = lengths(par)
    code = np.where(z >= hi, ABOVE_MAX, RUNNING)
    if STRAIGHTENS:
        code = np.where(z >= par.z0, JOINT_STRAIGHT, code)
    return np.where(z <= lo, BELOW_MIN, code)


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
    p = np.where(at_reset, p_before, p)
    z = np.where(at_reset, z_before, z)
    zdot = np.where(at_reset, zdot_before, zdot)
    finite = np.isfinite(p) & np.isfinite(z) & np.isfinite(zdot)
    z_finite = np.isfinite(z)
    code = range_code(z, par)
    code = np.where((code == RUNNING) & ~finite, NON_FINITE, code)
    code = np.where(at_reset, RUNNING, code)
    diverged = ~finite & (code != RUNNING)
    p = np.where(np.isfinite(p), p, p_before)
    z = np.where(np.isfinite(z), z, z_before)
    zdot = np.where(np.isfinite(zdot), zdot, zdot_before)
    rc = range_code(z, par)
    code = np.where(diverged & (rc != RUNNING), rc, code)
    ahead = range_code(z_before + zdot_before * REACH, par)  # the limit the load was running into
    code = np.where((code == NON_FINITE) & ~z_finite & (ahead != RUNNING), ahead, code)
    f_net = net_force(load_force(z, par), muscle_force(p, z, par), z, par)
    slip = ~(karnopp_stuck(zdot, f_net, par) & karnopp)
    stuck = ~slip & (code == RUNNING)
    zdot = np.where(stuck & ~at_reset, 0.0, zdot)
    zddot = np.where(slip & (code != NON_FINITE), slip_acceleration(f_net, zdot, par), 0.0)
    ended = code != RUNNING
    zddot = np.where(ended & ~np.isfinite(zddot), 0.0, zddot)
    zz = np.where(ended, np.minimum(z, par.z0), z) if STRAIGHTENS else z
    y = output(zz, par)
    ydot = output_rate(zz, zdot, par)
    y = np.where(ended, np.nan_to_num(y), y)
    ydot = np.where(ended, np.nan_to_num(ydot), ydot)
    return code, stuck, p, z, zdot, zddot, y, ydot


def _bound(v: Any) -> Any:
    """Into the observation Box [-OBS_BOUND, OBS_BOUND]; NaN -> 0."""
    return np.clip(np.where(v != v, 0.0, v), -OBS_BOUND, OBS_BOUND)


def observation(
    p: Any, y: Any, ydot: Any, error: Any, r0: Any, r1: Any, r2: Any, r3: Any, u: Any, scale: tuple,
    u_max: float,
) -> tuple:
    """The observation entries (``OBS_NAMES``) before the cast to float32, scaled and bounded.

    ``scale`` = (y centre, y span, y', y'', y''', error) of the plant kind (``pma_gym.plants``).
    """
    c, span, s1, s2, s3, se = scale
    return (
        _bound((p - P_CENTRE) / P_SPAN), _bound((y - c) / span), _bound(ydot / s1), _bound(error / se),
        _bound((r0 - c) / span), _bound(r1 / s1), _bound(r2 / s2), _bound(r3 / s3), _bound(u / u_max),
    )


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
    r = -(w_e * err**2 + w_u * (u / u_max) ** 2 + w_du * ((u - u_prev) / u_max) ** 2 + w_a * np.abs(err))
    return np.where(terminated, r - penalty * steps_left, r)


def after_transition(
    p: Any, z: Any, zdot: Any, p_before: Any, z_before: Any, zdot_before: Any, par: Any, karnopp: Any,
    at_reset: Any, k: Any, n_steps: Any, r0: Any, r1: Any, r2: Any, r3: Any, u: Any, u_prev: Any,
    scale: tuple, u_max: float, weights: tuple, penalty: float,
) -> tuple:
    """Everything of a step after the integrator: ``outcome``, the tracking error, observation,
    reward, terminated and truncated.

    ``k`` is the step count after the step and ``n_steps`` the episode's length; ``r0..r3`` the
    reference at the new time in output units. A plant that is ``at_reset`` (it was just reset, as
    the batched env's autoreset does) gets reward 0 and neither flag. Returns (code, stuck, p, z,
    zdot, zddot, y, error, reward, terminated, truncated, obs) with ``obs`` the tuple of entries;
    ``error`` is finite (0 where y - r0 is not), the observation gets y - r0 as it is.
    """
    code, stuck, p, z, zdot, zddot, y, ydot = outcome(p, z, zdot, p_before, z_before, zdot_before, par,
                                                      karnopp, at_reset)
    e = y - r0
    error = np.where(np.isfinite(e), e, 0.0)
    ended = code != RUNNING
    r = reward(error, u, u_prev, ended, n_steps - k + 1, scale, u_max, weights, penalty)
    obs = observation(p, y, ydot, e, r0, r1, r2, r3, u, scale, u_max)
    terminated = ended & ~at_reset
    truncated = ~(at_reset | ended) & (k >= n_steps)
    return code, stuck, p, z, zdot, zddot, y, error, np.where(at_reset, 0.0, r), terminated, truncated, obs
