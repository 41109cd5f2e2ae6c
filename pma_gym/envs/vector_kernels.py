"""numba kernels that finish a batched step: stick/termination (``fast`` ``post``), reward and
outputs of N envs in one call (``outcome``), their observations in another (``observe``).

The observation and reward are the single env's own functions ``base.observation_entries`` and
``base.step_reward``, compiled (plain float code); the physics part is ``fast.kernels``' ``post``.
Envs whose step diverged (an ended env with a non-finite state) are only flagged here: the
vector env patches them as the single env does (``PMAVectorEnv._patch_diverged``).
"""

from __future__ import annotations

import hashlib
import math
import types
from typing import Any

import numpy as np

from pma_gym.envs import base as _base
from pma_gym.model import fast

_FINISH: dict[tuple, Any] = {}
_SINGLE: dict[tuple, Any] = {}

post = observation_entries = step_reward = step = None  # bound per plant by ``finish_kernel``


def _t_outcome(p, z, zdot, c, is_karnopp, at_reset, ref, u, u_prev, k, n_steps, scale, u_max, weights,
               penalty, reward, error, code, stuck, zddot, y, ydot, terminated, truncated, bad):
    """Stick, termination, reward and the outputs of N envs after the physics (zdot in place).

    Every output is written for every env, without early exits, so the loop vectorises; the
    caller overwrites all outputs of the envs flagged ``bad`` (``PMAVectorEnv._finish_step``).
    """
    for i in range(p.shape[0]):
        cd, s, v, acc, yy, yd = post(p[i], z[i], zdot[i], c, i, is_karnopp[i], at_reset[i])
        zdot[i] = v
        code[i] = cd
        bad[i] = cd != 0 and not (math.isfinite(p[i]) and math.isfinite(z[i]) and math.isfinite(v))
        acc = acc if (cd == 0 or math.isfinite(acc)) else 0.0  # past the range (Fext undefined): no NaN
        e = yy - ref[0, i]
        ef = e if math.isfinite(e) else 0.0
        term = cd != 0
        r = step_reward(ef, u[i], u_prev[i], term, n_steps[i] - k[i] + 1, scale, u_max, weights, penalty)
        reset = at_reset[i]
        reward[i] = 0.0 if reset else r
        terminated[i] = term and not reset
        truncated[i] = not (reset or term) and k[i] >= n_steps[i]
        stuck[i] = s
        zddot[i] = acc
        y[i] = yy
        ydot[i] = yd
        error[i] = ef


def _t_observe(p, y, ydot, ref, u, scale, u_max, obs_t):
    """The observations of N envs as the rows of ``obs_t`` (9, N): one contiguous row per entry,
    which vectorises (the (N, 9) layout's stride-9 stores do not)."""
    for i in range(p.shape[0]):
        o = observation_entries(p[i], y[i], ydot[i], y[i] - ref[0, i], ref[0, i], ref[1, i], ref[2, i],
                                ref[3, i], u[i], scale, u_max)
        obs_t[0, i], obs_t[1, i], obs_t[2, i], obs_t[3, i], obs_t[4, i] = o[0], o[1], o[2], o[3], o[4]
        obs_t[5, i], obs_t[6, i], obs_t[7, i], obs_t[8, i] = o[5], o[6], o[7], o[8]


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
    """The compiled ``outcome`` (``_t_outcome``) and ``observe`` (``_t_observe``) of one plant
    (needs numba; arrays passed to them must not overlap)."""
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
        name = f"{load}_{valve}_{integrator}_{tag}"
        _FINISH[key] = types.SimpleNamespace(outcome=fast._clone(_t_outcome, glb, name, noalias=True),
                                             observe=fast._clone(_t_observe, glb, name, noalias=True))
    return _FINISH[key]


__all__ = ["finish_kernel", "single_kernel"]
