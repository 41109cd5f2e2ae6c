"""numba kernel that finishes a batched step: stick/termination (``fast`` ``post``), observation
and reward, for N envs in one call.

The observation and reward are the single env's own functions ``base.observation_entries`` and
``base.step_reward``, compiled (plain float code); the physics part is ``fast.kernels``' ``post``.
Envs whose step diverged (an ended env with a non-finite state) are only flagged here: the
vector env patches them as the single env does (``PMAVectorEnv._patch_diverged``).
"""

from __future__ import annotations

import hashlib
import math
from typing import Any

import numpy as np

from pma_gym.envs import base as _base
from pma_gym.model import fast

_FINISH: dict[tuple, Any] = {}
_SINGLE: dict[tuple, Any] = {}

post = observation_entries = step_reward = step = None  # bound per plant by ``finish_kernel``


def _t_finish(p, z, zdot, c, is_karnopp, at_reset, ref, u, u_prev, k, n_steps, scale, u_max, weights,
              penalty, obs, reward, error, code, stuck, zddot, y, terminated, truncated, bad):
    """Every output is written for every env, without early exits, so the loop vectorises; the
    caller overwrites all outputs of the envs flagged ``bad`` (``PMAVectorEnv._finish_step``)."""
    for i in range(p.shape[0]):
        cd, s, v, acc, yy, yd = post(p[i], z[i], zdot[i], c, i, is_karnopp[i], at_reset[i])
        zdot[i] = v
        code[i] = cd
        bad[i] = cd != 0 and not (math.isfinite(p[i]) and math.isfinite(z[i]) and math.isfinite(v))
        acc = acc if (cd == 0 or math.isfinite(acc)) else 0.0  # past the range (Fext undefined): no NaN
        e = yy - ref[0, i]
        ef = e if math.isfinite(e) else 0.0
        o = observation_entries(p[i], yy, yd, e, ref[0, i], ref[1, i], ref[2, i], ref[3, i], u[i], scale,
                                u_max)
        for j in range(9):
            obs[i, j] = o[j]
        term = cd != 0
        r = step_reward(ef, u[i], u_prev[i], term, n_steps[i] - k[i] + 1, scale, u_max, weights, penalty)
        reset = at_reset[i]
        reward[i] = 0.0 if reset else r
        terminated[i] = term and not reset
        truncated[i] = not (reset or term) and k[i] >= n_steps[i]
        stuck[i] = s
        zddot[i] = acc
        y[i] = yy
        error[i] = ef


def _t_single(p, z, zdot, u, u_prev, c, dt, substeps, is_karnopp, k, n_steps, r0, r1, r2, r3, scale, u_max,
              weights, penalty):
    """One single-env step in one call, for the common case (no parameter step due, no episode end):
    ``PMAEnv.step`` redoes any step that ends the episode on its general path."""
    p, z, zdot = step(p, z, zdot, u, c, 0, dt, substeps, is_karnopp)
    cd, s, zdot, acc, yy, yd = post(p, z, zdot, c, 0, is_karnopp, False)
    obs = np.empty(9, dtype=np.float32)
    if cd != 0:
        return cd, p, z, zdot, s, acc, yy, 0.0, 0.0, obs
    e = yy - r0
    ef = e if math.isfinite(e) else 0.0
    o = observation_entries(p, yy, yd, e, r0, r1, r2, r3, u, scale, u_max)
    for j in range(9):
        obs[j] = o[j]
    reward = step_reward(ef, u, u_prev, False, n_steps - k + 1, scale, u_max, weights, penalty)
    return cd, p, z, zdot, s, acc, yy, ef, reward, obs


def _source_tag() -> str:
    h = hashlib.sha1()
    for path in (_base.__file__, __file__):
        with open(path, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()[:10]


def single_kernel(load: str, valve: str, integrator: str) -> Any:
    """The compiled ``_t_single`` for one plant (needs numba)."""
    key = (load, valve, integrator)
    if key not in _SINGLE:
        finish_kernel(load, valve, integrator)
        _SINGLE[key] = fast._clone(_t_single, _GLOBALS[key], f"{load}_{valve}_{integrator}_{_source_tag()}")
        c = fast.pack_params(fast.PMAParams())[:, None]
        _SINGLE[key](2e5, 0.065, 0.0, 0.0, 0.0, c, 1e-3, 1, True, 1, 10, 0.06, 0.0, 0.0, 0.0,
                     (0.0, 1.0, 1.0, 1.0, 1.0, 1.0), 5.0, (1.0, 1.0, 1.0), 1.0)  # compile now
    return _SINGLE[key]


_GLOBALS: dict[tuple, dict] = {}


def finish_kernel(load: str, valve: str, integrator: str) -> Any:
    """The compiled ``_t_finish`` for one plant (needs numba)."""
    key = (load, valve, integrator)
    if key not in _FINISH:
        k = fast.kernels(load, valve, integrator)
        tag = _source_tag()
        obs_glb = dict(_base.__dict__)
        obs_glb["_bound"] = fast._clone(_base._bound, obs_glb, tag, inline=True)
        glb = dict(globals())
        glb.update(
            post=k.post,
            step=k.step,
            observation_entries=fast._clone(_base.observation_entries, obs_glb, tag, inline=True),
            step_reward=fast._clone(_base.step_reward, dict(_base.__dict__), tag, inline=True),
        )
        _GLOBALS[key] = glb
        _FINISH[key] = fast._clone(_t_finish, glb, f"{load}_{valve}_{integrator}_{tag}")
    return _FINISH[key]


__all__ = ["finish_kernel", "single_kernel"]
