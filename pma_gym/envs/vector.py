"""A native batched ``gymnasium.vector.VectorEnv``: N plants stepped as arrays in one call.

The N plants share one valve, integrator and plant kind; each has its own scenario (reference,
parameters and parameter schedule), friction law, seed and random generator. Physics comes from
the same model as the single env: ``Plant.step`` on arrays (``backend="numpy"``), or the numba
kernels of ``pma_gym.model.fast`` compiled from the same functions (``backend="numba"``, which
the default ``"auto"`` picks when numba is installed; their loop over plants runs as SIMD code).
With numba env i is bit for bit the single numba env (same kernels); numpy agrees with it to
rounding.
Observation, reward, termination and ``info`` are those of ``PMALengthEnv`` / ``PMAJointEnv``,
batched: ``info`` is a dict of arrays with ``_key`` masks, as gymnasium's vector envs give;
``ref`` and ``ref_output`` are ``(N, 4)`` float arrays, ``params`` a dict of ``(N,)`` arrays,
``friction``, ``scenario`` and ``termination_reason`` object arrays.

```python
import gymnasium as gym, pma_gym
envs = gym.make_vec("pma_gym/PMAJoint-v0", num_envs=1024, vectorization_mode="vector_entry_point",
                    scenario="random")
obs, info = envs.reset(seed=0)
```

Autoreset follows Gymnasium 1.x: ``autoreset_mode="next_step"`` (default, as ``SyncVectorEnv``)
resets an env on the step after it ended (that step returns the reset observation, reward 0,
no termination); ``"same_step"`` resets at once and puts ``final_obs`` / ``final_info`` in info.
``reset(seed=s)`` seeds env i with ``s + i`` (as ``SyncVectorEnv``), so env i reproduces a
single env reset with seed ``s + i``. ``options`` as the single env's, where ``scenario`` and
``state`` may also be lists with one entry per env, plus ``reset_mask``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from pma_gym.envs.base import OBS_BOUND, P_CENTRE, P_SPAN, PMAEnv, observation_entries, step_reward
from pma_gym.envs.batch_info import merge_info, scatter_info, take_info
from pma_gym.envs.joint import PMAJointEnv
from pma_gym.envs.length import PMALengthEnv
from pma_gym.envs.vector_kernels import finish_kernel
from pma_gym.envs.vector_reference import BatchedReference
from pma_gym.model import fast
from pma_gym.model.friction import karnopp_stuck
from pma_gym.model.load import angle_to_length_derivatives, joint_angle, joint_angle_rate
from pma_gym.model.plant import Plant
from pma_gym.params import PARAM_NAMES
from pma_gym.scenarios import ScenarioSampler, get_scenario
from pma_gym.validation import check_positive

_ENV_CLASSES: dict[str, type[PMAEnv]] = {"length": PMALengthEnv, "joint": PMAJointEnv}
_REASON_CODE = {r: c for c, r in enumerate(fast.REASONS)}


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class PMAVectorEnv(VectorEnv):
    """N PMA plants of one kind (``plant="length"`` or ``"joint"``) as one vector env.

    Args:
        num_envs: number of plants N.
        plant: ``"length"`` (as ``PMALengthEnv``) or ``"joint"`` (as ``PMAJointEnv``).
        scenario: one scenario (name, ``Scenario`` or ``ScenarioSampler``) for all envs, or a
            sequence of N of them.
        autoreset_mode: ``"next_step"`` (default), ``"same_step"`` or ``"disabled"``
            (``gymnasium.vector.AutoresetMode`` values work too).
        backend: ``"numba"`` (compiled kernels), ``"numpy"`` (no numba at all), or ``"auto"``
            (default): numba when installed (``self.backend`` says which); they agree to rounding.
        threads: numba threads for the integrator step (``numba.prange``); 1 (default) keeps
            one core free for the learner, 2 uses both cores of a small machine. Needs numba;
            the numbers do not depend on it (each plant is stepped alone).
        **env_kwargs: the single env's arguments (friction, valve, dt, substeps, u_max,
            params, error_weight, effort_weight, rate_weight, termination_penalty, integrator).
    """

    def __init__(
        self,
        num_envs: int = 1,
        plant: str = "length",
        scenario: Any = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        backend: str = "auto",
        render_mode: str | None = None,
        threads: int = 1,
        **env_kwargs: Any,
    ) -> None:
        check_positive("threads", threads, integer=True)
        check_positive("num_envs", num_envs, integer=True)
        if not isinstance(plant, str) or plant not in _ENV_CLASSES:
            raise ValueError(f"plant = {plant!r}; valid plants are {sorted(_ENV_CLASSES)}")
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}; the vector env does not render (use None)")
        env_kwargs.pop("max_episode_steps", None)  # make_vec passes the spec's; episodes end by scenario
        names = {m.name.lower(): m for m in AutoresetMode} | {m.value: m for m in AutoresetMode}
        mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) else names.get(autoreset_mode)
        if mode is None:
            raise ValueError(
                f"autoreset_mode = {autoreset_mode!r}; valid are {sorted(names)} or a gymnasium AutoresetMode"
            )
        n = int(num_envs)
        scen_list = self._scenario_list(scenario, n, "scenario")
        proto_cls = _ENV_CLASSES[plant]
        self._proto = proto_cls(scenario=scen_list[0], backend="numpy", **env_kwargs)
        self._sources = [get_scenario(s, plant) if s is not None else self._proto._scenario_arg
                         for s in scen_list]
        fast.resolve_backend(backend)  # checks the name, and that numba is there if asked for
        pr = self._proto
        compilable = pr.valve in ("thesis", "physical") and pr.integrator in ("rk4", "euler")
        use_numba = compilable and (backend == "numba" or (backend == "auto" and fast.HAVE_NUMBA))
        if threads > 1 and not use_numba:
            raise ValueError(f"threads = {threads!r} needs the numba backend (numba installed, backend "
                             f"'auto' or 'numba'), got backend {backend!r}")
        #: "numba" or "numpy"
        self.backend = "numba" if use_numba else "numpy"

        self.num_envs = n
        self.plant_kind = plant
        self.render_mode = None
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.autoreset_mode = mode
        self.single_observation_space = pr.observation_space
        self.single_action_space = pr.action_space
        self.observation_space = batch_space(pr.observation_space, n)
        self.action_space = batch_space(pr.action_space, n)
        self.dt, self.substeps, self.u_max = pr.dt, pr.substeps, pr.u_max
        self._joint = plant == "joint"
        self._scale = pr._scale
        load = "joint" if self._joint else "vertical"
        self._plant = Plant(load=load, valve=pr.valve, friction=self._stick_test, integrator=pr.integrator)
        self._kern = fast.kernels(load, pr.valve, pr.integrator) if use_numba else None
        self._finish = finish_kernel(load, pr.valve, pr.integrator) if use_numba else None
        self.threads = int(threads)
        if self.threads > 1:
            import numba

            numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))

        # per-env state
        self._rngs: list[np.random.Generator | None] = [None] * n
        self.np_random_seeds: list[int | None] = [None] * n
        self._scenarios: list[Any] = [None] * n
        self._params: list[Any] = [None] * n
        self._next_change = np.zeros(n, dtype=np.int64)
        self._next_t = np.full(n, np.inf)
        self._table = np.zeros((fast.N_PAR, n))
        self._cols = fast.par_columns(self._table)
        self._params_info: dict[str, np.ndarray] | None = None
        self._is_karnopp = np.ones(n, dtype=bool)
        self._friction_names = np.full(n, None, dtype=object)
        self._scenario_names = np.full(n, None, dtype=object)
        self._names_info: tuple[np.ndarray, np.ndarray] | None = None  # read-only copies for info
        self._ref = BatchedReference(n)
        self._ref_len = np.zeros((4, n))
        self._ref_len_version: tuple = (-1, -1)
        self._table_version = 0
        self._geometry = [fast.PAR_FIELDS.index("L"), fast.PAR_FIELDS.index("z0")]
        self._p, self._z, self._zdot = np.zeros(n), np.full(n, 0.065), np.zeros(n)
        self._u = np.zeros(n)
        self._k = np.zeros(n, dtype=np.int64)
        self._n_steps = np.ones(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False
        self._true = _readonly(np.ones(n, dtype=bool))

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _scenario_list(scenario: Any, n: int, name: str) -> list[Any]:
        if isinstance(scenario, (list, tuple)):
            if len(scenario) != n:
                raise ValueError(f"{name} has {len(scenario)} entries; it must have num_envs = {n}")
            return list(scenario)
        return [scenario] * n

    def _stick_test(self, zdot: Any, f_net: Any, params: Any) -> Any:
        """The per-env friction law: Karnopp where the env uses it, never stuck where viscous."""
        return karnopp_stuck(zdot, f_net, params) & self._is_karnopp

    def _set_params(self, i: int, params: Any) -> None:
        self._params[i] = params
        old = self._table[self._geometry, i].copy()
        fast.pack_params(params, self._table[:, i])
        self._params_info = None
        if not np.array_equal(old, self._table[self._geometry, i]):
            self._table_version += 1  # the joint geometry (L, z0) that maps references changed

    def _reset_env(self, i: int, seed: int | None, options: dict) -> None:
        """Reset env i exactly as ``PMAEnv.reset`` does (it runs the single env's own ``_start``)."""
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], self.np_random_seeds[i] = seeding.np_random(seed)
        source = self._sources[i]
        if "scenario" in options:
            source = get_scenario(options["scenario"][i], self.plant_kind)
        scenario = source.sample(self._rngs[i]) if isinstance(source, ScenarioSampler) else source
        pr = self._proto
        pr._start(scenario, options["state"][i] if "state" in options else None)
        pr._apply_schedule(0.0)
        self._scenarios[i] = scenario
        self._set_params(i, pr.params)
        self._next_change[i] = pr._next_change
        sched = scenario.schedule
        self._next_t[i] = sched[pr._next_change].t if pr._next_change < len(sched) else np.inf
        self._is_karnopp[i] = pr.friction == "karnopp"
        self._friction_names[i] = pr.friction
        self._scenario_names[i] = scenario.name
        self._names_info = None
        self._ref.set(i, scenario.reference)
        self._p[i], self._z[i], self._zdot[i] = pr.state
        self._u[i] = 0.0
        self._k[i] = 0
        self._n_steps[i] = pr._n_steps

    def _apply_schedules(self, t: np.ndarray) -> None:
        due = np.flatnonzero(self._next_t <= t + 1e-9)
        for i in due:
            sched = self._scenarios[i].schedule
            j, params = int(self._next_change[i]), self._params[i]
            while j < len(sched) and sched[j].t <= t[i] + 1e-9:
                params = params.with_changes(**sched[j].changes)
                j += 1
            self._next_change[i] = j
            self._next_t[i] = sched[j].t if j < len(sched) else np.inf
            self._set_params(int(i), params)

    def _params_dict(self, ix: Any = slice(None)) -> dict[str, np.ndarray]:
        """``info["params"]``: one array per parameter, with gymnasium's ``_name`` masks."""
        if not isinstance(ix, slice):
            true = np.ones(len(ix), dtype=bool)
            out = {name: self._table[j, ix] for j, name in enumerate(PARAM_NAMES)}
            out.update({"_" + name: true for name in PARAM_NAMES})
            return out
        if self._params_info is None:
            self._params_info = {
                name: _readonly(self._table[j].copy()) for j, name in enumerate(PARAM_NAMES)
            }
            self._params_info.update({"_" + name: self._true for name in PARAM_NAMES})
        return dict(self._params_info)

    def _physics(self, u: np.ndarray) -> None:
        if self._kern is not None:
            step = self._kern.step_batch_parallel if self.threads > 1 else self._kern.step_batch
            step(self._p, self._z, self._zdot, u, self._table, self.dt, self.substeps, self._is_karnopp)
        else:
            with np.errstate(all="ignore"):
                p, z, zdot = self._plant.step(self._p, self._z, self._zdot, u, self._cols, self.dt,
                                              self.substeps)
            self._p, self._z, self._zdot = (np.asarray(v, dtype=float) for v in (p, z, zdot))

    def _patch_diverged(self, code, stuck, zddot, y, ydot, before) -> None:
        """As ``PMAEnv.step``: an ended env whose state is not finite keeps, entry by entry, its
        values from before the step; reason, output and acceleration follow from that state."""
        with np.errstate(all="ignore"):
            bad = (code != 0) & ~(np.isfinite(self._p) & np.isfinite(self._z) & np.isfinite(self._zdot))
            if not bad.any():
                return
            ix = np.flatnonzero(bad)
            for arr, old in zip((self._p, self._z, self._zdot), before, strict=True):
                sub = arr[ix]
                arr[ix] = np.where(np.isfinite(sub), sub, old[ix])
            p, z, zdot = self._p[ix], self._z[ix], self._zdot[ix]
            par = fast.par_columns(self._table[:, ix])
            above = np.where(z >= par.z_upper, 4, 0)
            if self._joint:
                above = np.where(z >= par.z0, 3, above)
            in_range = np.where(z <= par.z_min, 2, above)
            code[ix] = np.where(in_range != 0, in_range, code[ix])
            stuck[ix] = False
            if self._joint:
                zz = np.minimum(z, par.z0)
                y[ix] = np.nan_to_num(joint_angle(zz, par))
                ydot[ix] = np.nan_to_num(joint_angle_rate(zz, zdot, par))
            else:
                y[ix], ydot[ix] = z, zdot
            f_net = self._plant.net_force(p, z, par)
            s = karnopp_stuck(zdot, f_net, par) & self._is_karnopp[ix]
            acc = np.where(s, 0.0, f_net - par.C * zdot) / par.ms  # Plant.acceleration
            zddot[ix] = np.where(code[ix] == 1, 0.0, acc)

    def _references(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference of every env at its time, in output and in length units, each (4, N)."""
        ref_out = self._ref(t)
        if not self._joint:
            return ref_out, ref_out
        if self._ref_len_version != (self._ref.version, self._table_version):
            self._ref_len = np.stack(angle_to_length_derivatives(*ref_out, self._cols))  # static rows
            self._ref_len_version = (self._ref.version, self._table_version)
            return ref_out, self._ref_len.copy()
        ref_len = self._ref_len.copy()
        dyn = self._ref.dynamic
        if dyn.size == self.num_envs:
            ref_len[:] = angle_to_length_derivatives(*ref_out, self._cols)
        elif dyn.size:
            geom = fast.par_columns(self._table[:, dyn])
            ref_len[:, dyn] = angle_to_length_derivatives(*ref_out[:, dyn], geom)
        return ref_out, ref_len

    def _post(self, ix: Any, at_reset: np.ndarray) -> tuple[np.ndarray, ...]:
        """Termination code, stick, zddot, y, ydot for envs ``ix`` (zdot zeroed in stick, in place)."""
        p, z, zdot = self._p[ix], self._z[ix], self._zdot[ix]
        m = p.shape[0]
        if self._kern is not None:
            table = self._table if isinstance(ix, slice) else self._table[:, ix]
            code = np.empty(m, dtype=np.int64)
            stuck = np.empty(m, dtype=bool)
            zddot, y, ydot = np.empty(m), np.empty(m), np.empty(m)
            zdot = zdot.copy()
            self._kern.post_batch(p, z, zdot, table, self._is_karnopp[ix], at_reset, code, stuck, zddot,
                                  y, ydot)
            self._zdot[ix] = zdot
            return code, stuck, zddot, y, ydot
        par = self._cols if isinstance(ix, slice) else fast.par_columns(self._table[:, ix])
        with np.errstate(all="ignore"):
            finite = np.isfinite(p) & np.isfinite(z) & np.isfinite(zdot)
            above = np.where(z >= par.z_upper, 4, 0)
            if self._joint:
                above = np.where(z >= par.z0, 3, above)
            code = np.where(z <= par.z_min, 2, above)  # a finite length past the range names the cause
            code = np.where((code == 0) & ~finite, 1, code)
            code[at_reset] = 0
            f_net = self._plant.net_force(p, z, par)
            s = karnopp_stuck(zdot, f_net, par) & self._is_karnopp[ix]
            stuck = s & (code == 0)
            zdot = np.where(stuck & ~at_reset, 0.0, zdot)
            zddot = np.where(s | (code == 1), 0.0, (f_net - par.C * zdot) / par.ms)
            self._zdot[ix] = zdot
            if self._joint:
                zz = np.where(code == 0, z, np.minimum(z, par.z0))
                y = joint_angle(zz, par)
                ydot = joint_angle_rate(zz, zdot, par)
                bad = code != 0
                y = np.where(bad, np.nan_to_num(y), y)
                ydot = np.where(bad, np.nan_to_num(ydot), ydot)
            else:
                y, ydot = z.copy(), zdot.copy()
        return code, stuck, zddot, np.asarray(y, dtype=float), np.asarray(ydot, dtype=float)

    def _observe(
        self, ix: Any, at_reset: np.ndarray, before: tuple | None = None
    ) -> tuple[np.ndarray, dict, np.ndarray, np.ndarray]:
        """Observation and info of envs ``ix``; also the termination code and the info error.

        ``before``: the full state arrays before the step; an env whose step diverged gets its last
        finite state back, as the single env does.
        """
        code, stuck, zddot, y, ydot = self._post(ix, at_reset)
        if before is not None:
            self._patch_diverged(code, stuck, zddot, y, ydot, before)
        ended = code != 0
        if ended.any():  # past the range (Fext undefined): no NaN, as the single env
            zddot[ended & ~np.isfinite(zddot)] = 0.0
        t_all = self._k * self.dt
        ref_out, ref_len = self._references(t_all)
        t = t_all if isinstance(ix, slice) else t_all[ix]
        if not isinstance(ix, slice):
            ref_out, ref_len = ref_out[:, ix], ref_len[:, ix]
        p, u = self._p[ix], self._u[ix]
        c, span, s1, s2, s3, se = self._scale
        raw = np.empty((9, p.shape[0]))
        with np.errstate(all="ignore"):
            error = np.subtract(y, ref_out[0])
            np.subtract(p, P_CENTRE, out=raw[0])
            raw[0] /= P_SPAN
            np.subtract(y, c, out=raw[1])
            raw[1] /= span
            np.divide(ydot, s1, out=raw[2])
            np.divide(error, se, out=raw[3])
            np.subtract(ref_out[0], c, out=raw[4])
            raw[4] /= span
            np.divide(ref_out[1:4], np.array([[s1], [s2], [s3]]), out=raw[5:8])
            np.divide(u, self.u_max, out=raw[8])
            np.nan_to_num(raw, copy=False, nan=0.0, posinf=OBS_BOUND, neginf=-OBS_BOUND)
            np.clip(raw, -OBS_BOUND, OBS_BOUND, out=raw)
        obs = raw.T.astype(np.float32, order="C")
        ref_out, ref_len = ref_out.T, ref_len.T
        error = np.where(np.isfinite(error), error, 0.0)
        info = self._build_info(ix, t, ref_out, ref_len, stuck, np.where(stuck, 0.0, zddot), y, error, code)
        return obs, info, code, error

    def _names_dict(self, ix: Any) -> dict[str, np.ndarray]:
        """``info["friction"]`` and ``info["scenario"]``: copies, read-only and kept until a reset
        changes them (copying object arrays costs more than the rest of ``info``)."""
        if not isinstance(ix, slice):
            return {"friction": self._friction_names[ix], "scenario": self._scenario_names[ix]}
        if self._names_info is None:
            names = (self._friction_names, self._scenario_names)
            self._names_info = tuple(_readonly(a.copy()) for a in names)
        return {"friction": self._names_info[0], "scenario": self._names_info[1]}

    def _build_info(self, ix, t, ref_out, ref_len, stuck, zddot, y, error, code) -> dict[str, Any]:
        p, z, zdot, u = self._p[ix], self._z[ix], self._zdot[ix], self._u[ix]
        m = p.shape[0]
        true = self._true if m == self.num_envs else np.ones(m, dtype=bool)
        info: dict[str, Any] = {
            "t": t, "p": p.copy(), "z": z.copy(), "zdot": zdot.copy(),
            "zddot": zddot, "y": y, "error": error,
            "ref": ref_len, "ref_output": ref_out,
            "params": self._params_dict(ix),
            "stick": stuck, "u": u.copy(), **self._names_dict(ix),
        }
        if self._joint:
            info["alpha"] = y
        for key in list(info):
            info["_" + key] = true
        ended = code != 0
        if ended.any():
            reasons = np.full(m, None, dtype=object)
            reasons[ended] = [fast.REASONS[c] for c in code[ended]]
            info["termination_reason"] = reasons
            info["_termination_reason"] = ended
        return info

    def _finish_step(self, resetting: np.ndarray, before: tuple, u_prev: np.ndarray):
        """The numba path of ``step`` after the physics: kernels for stick, termination, reward and
        observation of all envs (``vector_kernels``), then the rare diverged envs."""
        n = self.num_envs
        t = self._k * self.dt
        ref_out, ref_len = self._references(t)
        reward, error, zddot, y, ydot = (np.empty(n) for _ in range(5))
        code = np.empty(n, dtype=np.int64)
        stuck, terminated, truncated, bad = (np.empty(n, dtype=bool) for _ in range(4))
        pr = self._proto
        self._finish.outcome(self._p, self._z, self._zdot, self._table, self._is_karnopp, resetting, ref_out,
                             self._u, u_prev, self._k, self._n_steps, self._scale, self.u_max, pr.weights,
                             pr.termination_penalty, reward, error, code, stuck, zddot, y, ydot, terminated,
                             truncated, bad)
        obs_t = np.empty((9, n), dtype=np.float32)
        self._finish.observe(self._p, y, ydot, ref_out, self._u, self._scale, self.u_max, obs_t)
        obs = obs_t.T.copy()  # C order, as the single envs' observations stacked
        if bad.any():
            self._patch_diverged(code, stuck, zddot, y, ydot, before)
            for i in np.flatnonzero(bad):
                acc = zddot[i] if math.isfinite(zddot[i]) else 0.0
                zddot[i] = acc
                e = y[i] - ref_out[0, i]
                error[i] = e if math.isfinite(e) else 0.0
                obs[i] = observation_entries(self._p[i], y[i], ydot[i], e, *ref_out[:, i], self._u[i],
                                             self._scale, self.u_max)
                terminated[i], truncated[i] = True, False
                reward[i] = step_reward(error[i], self._u[i], u_prev[i], True,
                                        int(self._n_steps[i] - self._k[i] + 1), self._scale, self.u_max,
                                        pr.weights, pr.termination_penalty)
        info = self._build_info(slice(None), t, ref_out.T, ref_len.T, stuck, zddot, y, error, code)
        return obs, info, code, reward, terminated, truncated

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        unknown = sorted(set(options) - {"scenario", "state"})
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {unknown}; valid are ['reset_mask', 'scenario', 'state']"
            )
        n = self.num_envs
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed has {len(seeds)} entries; it must be an int, None or num_envs = {n}")
        if "scenario" in options:
            options["scenario"] = self._scenario_list(options["scenario"], n, "options['scenario']")
        if "state" in options:
            st = options["state"]
            try:
                arr = np.asarray(st, dtype=float)
            except (TypeError, ValueError):
                arr = np.empty(0)
            if arr.shape == (3,):
                options["state"] = [tuple(arr)] * n
            elif arr.shape == (n, 3):
                options["state"] = [tuple(row) for row in arr]
            else:
                raise ValueError(
                    f"options['state'] = {st!r} must be (p, z, zdot) or one per env, shape ({n}, 3)"
                )
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.dtype != np.bool_ or mask.shape != (n,) or not mask.any():
                raise ValueError(
                    f"options['reset_mask'] = {mask!r} must be a bool array of shape ({n},) with a True"
                )
            if not self._started:
                raise ValueError("options['reset_mask'] needs a full reset first")
        ix = np.flatnonzero(mask)
        for i in ix:
            self._reset_env(int(i), seeds[i], options)
        self._started = True
        self._autoreset[ix] = False
        at_reset = np.ones(len(ix), dtype=bool)
        sel = slice(None) if len(ix) == n else ix
        obs, info, _, _ = self._observe(sel, at_reset)
        if len(ix) != n:
            info = scatter_info(info, ix, self.num_envs)
            full = self._last_obs.copy()  # the others keep their last observation, as SyncVectorEnv
            full[ix] = obs
            obs = full
        self._last_obs = obs
        return obs, info

    def step(self, actions: Any):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions, dtype=float)
        if a.size != n or not np.all(np.isfinite(a)):
            raise ValueError(
                f"actions of shape {np.shape(actions)} are not allowed; they must be {n} finite voltages "
                f"in [-{self.u_max:g}, {self.u_max:g}] V, shape ({n}, 1) (out-of-range values are clipped)"
            )
        u = np.clip(a.reshape(n), -self.u_max, self.u_max)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(
                f"envs {np.flatnonzero(self._autoreset).tolist()} have ended; with autoreset_mode "
                "'disabled' reset them with options={'reset_mask': ...}"
            )
        resetting = self._autoreset.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else \
            np.zeros(n, dtype=bool)
        any_reset = bool(resetting.any())
        if any_reset:
            rix = np.flatnonzero(resetting)
            for i in rix:
                self._reset_env(int(i), None, {})
            u = np.where(resetting, 0.0, u)
            saved = (self._p[rix].copy(), self._z[rix].copy(), self._zdot[rix].copy())
        u_prev = self._u.copy()
        self._u = u
        # the state before the step (for diverged envs); numpy's step returns new arrays
        before = (self._p, self._z, self._zdot) if self._kern is None else \
            (self._p.copy(), self._z.copy(), self._zdot.copy())
        self._physics(u)
        if any_reset:
            self._p[rix], self._z[rix], self._zdot[rix] = saved
            self._k += ~resetting
        else:
            self._k += 1
        self._apply_schedules(self._k * self.dt)  # as the single env: info at t shows params from t on
        if self._finish is not None:
            obs, info, code, reward, terminated, truncated = self._finish_step(resetting, before, u_prev)
        else:
            obs, info, code, error = self._observe(slice(None), resetting, before)
            w_e, w_u, w_du = self._proto.weights
            err = error / self._scale[5]
            reward = -(w_e * err**2 + w_u * (u / self.u_max) ** 2 + w_du * ((u - u_prev) / self.u_max) ** 2)
            terminated = code != 0
            reward = np.where(
                terminated, reward - self._proto.termination_penalty * (self._n_steps - self._k + 1), reward
            )
            truncated = ~terminated & (self._k >= self._n_steps)
            if any_reset:
                reward[resetting] = 0.0
                truncated[resetting] = False
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            dix = np.flatnonzero(done)
            final_obs = np.full(n, None, dtype=object)
            for i in dix:
                final_obs[i] = obs[i].copy()
            final_info = scatter_info(take_info(info, dix), dix, n)
            for i in dix:
                self._reset_env(int(i), None, {})
            robs, rinfo, _, _ = self._observe(dix, np.ones(len(dix), dtype=bool))
            obs[dix] = robs
            info = merge_info(info, rinfo, dix, n)
            info["final_obs"], info["_final_obs"] = final_obs, done
            info["final_info"], info["_final_info"] = final_info, done
        self._autoreset = done
        self._last_obs = obs
        return obs, reward, terminated, truncated, info

    # ------------------------------------------------------------------ access
    @property
    def scenarios(self) -> list[Any]:
        """The scenario each env currently runs."""
        return list(self._scenarios)

    def get_attr(self, name: str) -> tuple:
        """Per-env values of an attribute of the single-env interface (``scenario``, ``params``)."""
        if name == "scenario":
            return tuple(self._scenarios)
        if name == "params":
            return tuple(self._params)
        return tuple(getattr(self._proto, name) for _ in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        self._proto.close()


class PMALengthVectorEnv(PMAVectorEnv):
    """``PMAVectorEnv`` of the length plant (vector entry point of ``pma_gym/PMALength-v0``)."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, plant="length", **kwargs)


class PMAJointVectorEnv(PMAVectorEnv):
    """``PMAVectorEnv`` of the joint plant (vector entry point of ``pma_gym/PMAJoint-v0``)."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, plant="joint", **kwargs)


__all__ = ["PMAJointVectorEnv", "PMALengthVectorEnv", "PMAVectorEnv"]
