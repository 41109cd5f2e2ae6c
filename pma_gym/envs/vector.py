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
``plant_params`` a ``pma_gym.model.fast.ParTuple`` of read-only ``(N,)`` arrays (the parameters as
the step uses them), ``friction``, ``scenario`` and ``termination_reason`` object arrays.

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

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from pma_gym.envs import rules
from pma_gym.envs.backend import select_backend, stepper
from pma_gym.envs.batch_info import merge_info, scatter_info, take_info
from pma_gym.envs.engine import check_actions, check_options, per_env, readonly, spread_seeds, step_info
from pma_gym.envs.episode import EnvSettings, pick_scenario, start_episode
from pma_gym.envs.rows import Rows
from pma_gym.plants import PlantKind
from pma_gym.scenarios import FixedScenarioSet, Scenario, get_scenario
from pma_gym.validation import check_positive


class PMAVectorEnv(VectorEnv):
    """N PMA plants of one kind (``plant="length"`` or ``"joint"``, or a ``PlantKind``) as one vector env.

    Args:
        num_envs: number of plants N.
        plant: ``"length"`` (as ``PMALengthEnv``), ``"joint"`` (as ``PMAJointEnv``) or a ``PlantKind``.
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

    #: same-step autoreset builds ``final_info`` with ``termination_reason`` alone and leaves the
    #: reset rows of ``info`` at their ended step's values (for a wrapper that reads no more)
    lean_final_info: bool = False

    def __init__(
        self,
        num_envs: int = 1,
        plant: str | PlantKind = "length",
        scenario: Any = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        backend: str = "auto",
        render_mode: str | None = None,
        threads: int = 1,
        max_episode_steps: int | None = None,
        **env_kwargs: Any,
    ) -> None:
        check_positive("threads", threads, integer=True)
        check_positive("num_envs", num_envs, integer=True)
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}; the vector env does not render (use None)")
        if max_episode_steps is not None:  # gym.make_vec passes it through; ignoring it would be silent
            raise ValueError(
                f"max_episode_steps = {max_episode_steps!r}: the batched env ends each episode at its "
                "scenario's duration; give a scenario with the duration you want, or use "
                "vectorization_mode='sync' for a time limit"
            )
        names = {m.name.lower(): m for m in AutoresetMode} | {m.value: m for m in AutoresetMode}
        mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) else names.get(autoreset_mode)
        if mode is None:
            raise ValueError(
                f"autoreset_mode = {autoreset_mode!r}; valid are {sorted(names)} or a gymnasium AutoresetMode"
            )
        self.settings = cfg = EnvSettings(plant=plant, **env_kwargs)
        n = int(num_envs)
        resolved: dict[int, Any] = {}  # one source per given object: envs of one sampler reset together
        self._sources = [resolved.setdefault(id(s), cfg.scenario_source(s)) if id(s) not in resolved
                         else resolved[id(s)] for s in per_env(scenario, n, "scenario")]
        self.backend = select_backend(backend, cfg.valve, cfg.integrator, cfg.law)
        if threads > 1 and self.backend != "numba":
            raise ValueError(f"threads = {threads!r} needs the numba backend (numba installed, backend "
                             f"'auto' or 'numba'), got backend {backend!r}")
        self._step_fn = stepper(cfg.kind, cfg.valve, cfg.integrator, self.backend, cfg.law)
        self.force_law = cfg.law
        self.threads = int(threads)
        if self.threads > 1:
            import numba

            numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))

        self.num_envs = n
        self.plant_kind = cfg.plant  # the kind's name
        self.render_mode = None
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.autoreset_mode = mode
        self.dt, self.substeps, self.u_max = cfg.dt, cfg.substeps, cfg.u_max
        self._rig = cfg.rig()
        self.sensors, self.valve_dynamics = self._rig.sensors, self._rig.valve
        self.obs_names = self._rig.obs_names
        self.single_action_space = spaces.Box(-self.u_max, self.u_max, (1,), dtype=np.float32)
        self.single_observation_space = spaces.Box(-rules.OBS_BOUND, rules.OBS_BOUND, (len(self.obs_names),),
                                                   dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self.kind = cfg.kind
        self._consts = (cfg.dt, cfg.substeps, cfg.kind.output_scale, cfg.u_max, cfg.weights,
                        cfg.termination_penalty)

        # per-env state: the episodes (``Rows``), their generators and seeds
        self._rows = rows = Rows(cfg, n, self._rig)
        self._rngs = rows.rngs
        self.np_random_seeds: list[int | None] = [None] * n
        #: the start (``Episode``) of each fixed scenario given at construction, made at its first reset
        fixed = [s for src in self._sources
                 for s in (src.scenarios if isinstance(src, FixedScenarioSet) else [src])]
        self._starts: dict[int, Any] = {id(s): None for s in fixed if isinstance(s, Scenario)}
        self._par, self._table = rows.par, rows.table  # the parameters acting now and their steps
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False
        self._true = readonly(np.ones(n, dtype=bool))

    # ------------------------------------------------------------------ helpers
    def _reset_rows(self, ix: np.ndarray, seeds: Sequence[int | None] | None, options: dict) -> None:
        """Start new episodes in envs ``ix``: the envs of a sampler that draws arrays (``draw``)
        in one call per sampler, the others one by one as the single env's reset does."""
        batches: dict[int, tuple[Any, list[int]]] = {}
        given: dict[int, Any] = {}  # options' scenarios, resolved once per object
        for i in ix:
            i = int(i)
            seed = None if seeds is None else seeds[i]
            if seed is not None or self._rngs[i] is None:
                self._rngs[i], self.np_random_seeds[i] = seeding.np_random(seed)
            source = self._sources[i]
            if "scenario" in options:
                entry = options["scenario"][i]
                if id(entry) not in given:
                    given[id(entry)] = get_scenario(entry, self.plant_kind)
                source = given[id(entry)]
            if hasattr(source, "draw") and "state" not in options:
                batches.setdefault(id(source), (source, []))[1].append(i)
            else:
                self._reset_env(i, source, options["state"][i] if "state" in options else None)
        for source, rows in batches.values():
            self._rows.start_drawn(np.array(rows), source.draw([self._rngs[i] for i in rows]))

    def _reset_env(self, i: int, source: Any, state: Any) -> None:
        """Start a new episode in env i, as the single env's reset does (``start_episode``); the
        start of a fixed scenario given at construction is made once and reused."""
        scenario = pick_scenario(source, self._rngs[i])
        ep = self._starts.get(id(scenario)) if state is None else None
        if ep is None or ep.scenario is not scenario:
            ep = start_episode(self.settings, scenario, state)
            if state is None and id(scenario) in self._starts:
                self._starts[id(scenario)] = ep
        self._rows.start(i, ep)

    def _observe_reset(self, ix: np.ndarray, with_info: bool = True) -> tuple[np.ndarray, dict | None]:
        """Observation and info (None unless ``with_info``) of the envs ``ix`` just reset: the
        shared step with ``at_reset``."""
        rows = self._rows
        table = self._table[:, ix]
        ref_out = rows.ref(rows.k * self.dt, ix)
        sub = (rows.p[ix], rows.z[ix], rows.zdot[ix], rows.u[ix], rows.u[ix], rows.u[ix])
        out = self._step_fn.step(*sub, table, table, rows.is_karnopp[ix], np.ones(len(ix), dtype=bool),
                                 rows.k[ix], rows.n_steps[ix], ref_out, self._consts)
        code, stuck, _, _, _, zddot, y, error = out[:8]
        obs, readings = out[-1], None
        if self._rig.measured:
            obs, *readings = rows.observe_reset(ix, rows.p[ix], y, ref_out, rows.u[ix])
        if not with_info:
            return obs, None
        info = self._build_info(ix, rows.k[ix] * self.dt, ref_out.T, rows.lengths_of(ix, ref_out).T, stuck,
                                zddot, y, error, code, rows.u[ix], readings)
        return obs, info

    def _build_info(self, ix, t, ref_out, ref_len, stuck, zddot, y, error, code, u_plant,
                    readings) -> dict[str, Any]:
        rows = self._rows
        p, z, zdot, u = rows.p[ix], rows.z[ix], rows.zdot[ix], rows.u[ix]
        m = p.shape[0]
        true = self._true if m == self.num_envs else np.ones(m, dtype=bool)
        info = step_info(self.kind, t, p.copy(), z.copy(), zdot.copy(), zddot, y, error, ref_len, ref_out,
                         *self._par.info(ix, true), stuck, u.copy(), *rows.names(ix),
                         None if self._rig.ideal_valve else u_plant.copy(), readings)
        if self._rig.drawn:  # the figures of the rigs drawn for these episodes
            info["rig"] = {**(fig := self._rig.figures(ix)), **{"_" + k: true for k in fig}}
        for key in list(info):
            info["_" + key] = true
        ended = code != 0
        if ended.any():
            reasons = np.full(m, None, dtype=object)
            reasons[ended] = [rules.REASONS[c] for c in code[ended]]
            info["termination_reason"] = reasons
            info["_termination_reason"] = ended
        return info

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        n = self.num_envs
        mask, options = check_options(options, n, batched=True)
        seeds = spread_seeds(seed, n)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        elif not self._started:
            raise ValueError("options['reset_mask'] needs a full reset first")
        ix = np.flatnonzero(mask)
        self._reset_rows(ix, seeds, options)
        self._rows.reset_rig(None if len(ix) == n else mask)
        self._started = True
        self._autoreset[ix] = False
        obs, info = self._observe_reset(ix)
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
        u = check_actions(actions, n, self.u_max)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(
                f"envs {np.flatnonzero(self._autoreset).tolist()} have ended; with autoreset_mode "
                "'disabled' reset them with options={'reset_mask': ...}"
            )
        resetting = self._autoreset.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else \
            np.zeros(n, dtype=bool)
        if resetting.any():
            self._reset_rows(np.flatnonzero(resetting), None, {})
            u = np.where(resetting, 0.0, u)
            self._rows.reset_rig(resetting)
        rows = self._rows
        u_plant = self._rig.valve_voltage(u)
        u_prev = rows.u
        rows.u = u
        rows.k += ~resetting
        c_step = self._par.advance(rows.k * self.dt)  # new values act from the step's end on
        t = rows.k * self.dt
        ref_out, ref_len = rows.references(t)
        code, stuck, rows.p, rows.z, rows.zdot, zddot, y, error, reward, terminated, truncated, obs = \
            self._step_fn.step(rows.p, rows.z, rows.zdot, u, u_prev, u_plant, c_step, self._table,
                               rows.is_karnopp, resetting, rows.k, rows.n_steps, ref_out, self._consts,
                               self.threads)
        readings = None
        if self._rig.measured:
            obs, *readings = rows.observe(rows.p, y, ref_out, u, fresh=resetting)
        info = self._build_info(slice(None), t, ref_out.T, ref_len.T, stuck, zddot, y, error, code, u_plant,
                                readings)
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            dix = np.flatnonzero(done)
            final_obs = np.full(n, None, dtype=object)
            for i in dix:
                final_obs[i] = obs[i].copy()
            lean = self.lean_final_info  # the step's termination reasons are final_info's own
            final_info = {k: info[k] for k in ("termination_reason", "_termination_reason") if k in info} \
                if lean else scatter_info(take_info(info, dix), dix, n)
            self._reset_rows(dix, None, {})
            self._rows.reset_rig(done)
            robs, rinfo = self._observe_reset(dix, with_info=not lean)
            obs[dix] = robs
            if not lean:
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
        return [self._rows.scenario(i) for i in range(self.num_envs)]

    def get_attr(self, name: str) -> tuple:
        """Per-env values of an attribute of the single-env interface (``scenario``, ``params``,
        or a setting shared by all envs: ``dt``, ``u_max``, ``valve``, ...)."""
        if name == "scenario":
            return tuple(self.scenarios)
        if name == "params":
            return tuple(self._par.param_set(i) for i in range(self.num_envs))
        if name in ("dt", "substeps", "u_max", "plant_kind", "backend"):
            value = getattr(self, name)
        elif name in ("valve", "integrator", "friction", "weights", "termination_penalty", "base_params"):
            value = getattr(self.settings, "friction" if name == "friction" else name)
        else:
            raise AttributeError(f"the batched env has no per-env attribute {name!r}")
        return tuple(value for _ in range(self.num_envs))


class PMALengthVectorEnv(PMAVectorEnv):
    """``PMAVectorEnv`` of the length plant (vector entry point of ``pma_gym/PMALength-v0``)."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, plant="length", **kwargs)


class PMAJointVectorEnv(PMAVectorEnv):
    """``PMAVectorEnv`` of the joint plant (vector entry point of ``pma_gym/PMAJoint-v0``)."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, plant="joint", **kwargs)


__all__ = ["PMAJointVectorEnv", "PMALengthVectorEnv", "PMAVectorEnv"]
