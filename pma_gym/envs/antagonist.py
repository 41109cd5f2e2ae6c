"""``pma_gym/PMAAntagonist-v0``: the antagonistic joint as a Gymnasium env, single and batched.

Both classes are views of one batched engine (``pma_gym.envs.antagonist_engine``): the vector env
steps N plants in one array call, the single env is its N = 1 case, so there is one step.

```python
import gymnasium as gym, pma_gym
env = gym.make("pma_gym/PMAAntagonist-v0", scenario="antagonist-sine")
envs = gym.make_vec("pma_gym/PMAAntagonist-v0", num_envs=256, vectorization_mode="vector_entry_point",
                    scenario="random")
```

The plant is the ``"antagonist"`` row of ``pma_gym.plants.PLANTS`` (an ``AntagonistKind``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from pma_gym.envs.antagonist_engine import AntagonistEngine, check_state, resolve_run
from pma_gym.envs.engine import check_actions, check_options, check_seed, one_action, per_env, spread_seeds
from pma_gym.envs.rules import OBS_BOUND
from pma_gym.plants import PLANTS
from pma_gym.validation import check_positive

KIND = PLANTS["antagonist"]
_AUTORESET = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}


def _spaces(u_max: float) -> tuple[spaces.Box, spaces.Box]:
    """(action, observation) spaces of one plant: the kind's voltages and scaled observation entries."""
    return (spaces.Box(-u_max, u_max, (KIND.action_size,), dtype=np.float32),
            spaces.Box(-OBS_BOUND, OBS_BOUND, (len(KIND.obs_names),), dtype=np.float32))


def _scalars(params: Any) -> Any:
    """A parameter object of a batch of one with its array fields as plain numbers."""
    arrays = {f.name: float(np.ravel(getattr(params, f.name))[0]) for f in dataclasses.fields(params)
              if f.init and np.ndim(getattr(params, f.name)) > 0}
    return params.with_changes(**arrays) if arrays else params


class PMAAntagonistVectorEnv(VectorEnv):
    """N antagonistic joints as one ``gymnasium.vector.VectorEnv`` (see ``PMAAntagonistEnv``).

    Args:
        num_envs: number of plants N.
        scenario: one scenario (catalogue name, ``"random"``, a ``Run`` or a ``RunSampler``) for all
            envs, or N of them.
        autoreset_mode: ``"next_step"`` (as ``SyncVectorEnv``'s default): an env that ended resets
            on the next step, which returns its reset observation, reward 0 and no end; or
            ``"same_step"``: it resets in the step that ended it, which returns its reset
            observation with ``info["final_obs"]`` / ``info["final_info"]`` (for SB3).
        **kwargs: the single env's plant and reward arguments (valve, force_law, friction, dt,
            substeps, u_max, params, joint, weights, scales, termination_penalty, backend).

    ``reset(seed=s)`` seeds env i with ``s + i``, so env i reproduces a single env reset with seed
    ``s + i``; ``options`` as the single env's, where ``scenario`` and ``state`` may also be lists
    with one entry per env, and ``reset_mask`` (a bool array) resets only those envs. ``info`` is
    a dict of arrays over the envs with gymnasium's ``_key`` masks; ``termination_reason`` is
    present (masked) only where an env ended early.
    """

    def __init__(self, num_envs: int = 1, scenario: Any = None,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, max_episode_steps: int | None = None, **kwargs: Any) -> None:
        n = check_positive("num_envs", num_envs, integer=True)
        if render_mode is not None:
            raise ValueError(f"render_mode = {render_mode!r}; the vector env does not render (use None)")
        if max_episode_steps is not None:
            raise ValueError(f"max_episode_steps = {max_episode_steps!r}: each episode ends at its run's "
                             "duration; give a Run of the duration you want")
        mode = _AUTORESET.get(autoreset_mode, autoreset_mode)  # type: ignore[call-overload]
        if mode not in _AUTORESET.values():
            raise ValueError(f"autoreset_mode = {autoreset_mode!r} is not allowed; "
                             f"valid are {list(_AUTORESET)}")
        self.autoreset_mode = mode
        self.engine = AntagonistEngine(n, **kwargs)
        self._scenarios = [resolve_run(s) for s in per_env(scenario, n, "scenario")]
        self.num_envs, self.render_mode, self.u_max = n, None, self.engine.u_max
        self.metadata = {"autoreset_mode": self.autoreset_mode, "render_modes": []}
        self.single_action_space, self.single_observation_space = _spaces(self.u_max)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        n = self.engine.n
        mask, options = check_options(options, n, batched=True, state_names=KIND.state_names)
        seeds = spread_seeds(seed, n)
        if mask is not None and not self._started:
            raise ValueError("options['reset_mask'] needs a full reset first")
        ix = np.arange(n) if mask is None else np.flatnonzero(mask)
        for i in ix:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
        scenarios = self._scenarios
        if "scenario" in options:
            scenarios = [resolve_run(s) for s in options["scenario"]]
        states = None
        if options.get("state") is not None:
            states = [check_state(options["state"][i]) for i in ix]
        self.engine.reset(ix, [scenarios[i] for i in ix], [self._rngs[i] for i in ix], states)
        self._autoreset[ix] = False
        self._started = True
        return self.engine.observation(), self._info(np.zeros(n, dtype=np.int64))

    def step(self, actions: Any):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        eng = self.engine
        u = check_actions(actions, eng.n, self.u_max, size=KIND.action_size)
        resetting = self._autoreset.copy()
        if resetting.any():
            rows = np.flatnonzero(resetting)
            eng.reset(rows, [self._scenarios[i] for i in rows], [self._rngs[i] for i in rows])
            u[rows] = 0.0
        reward, code = eng.step(u, ~resetting)
        terminated = code > 0
        truncated = eng.truncated() & ~terminated & ~resetting
        self._autoreset = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            return self._same_step(reward, terminated, truncated, code)
        return eng.observation(), reward, terminated, truncated, self._info(code)

    def _same_step(self, reward: np.ndarray, terminated: np.ndarray, truncated: np.ndarray,
                   code: np.ndarray) -> tuple:
        """The step's results where the envs that ended reset at once: their final observation and
        info go into ``info["final_obs"]`` / ``info["final_info"]`` (masked ``_final_obs``)."""
        eng, ended = self.engine, self._autoreset.copy()
        if not ended.any():
            return eng.observation(), reward, terminated, truncated, self._info(code)
        final_obs, final_info = eng.observation(), self._info(code)
        rows = np.flatnonzero(ended)
        eng.reset(rows, [self._scenarios[i] for i in rows], [self._rngs[i] for i in rows])
        self._autoreset[:] = False
        info = self._info(np.zeros(eng.n, dtype=np.int64))  # the reset envs' start, the others' step
        info.update(final_obs=final_obs, _final_obs=ended, final_info=final_info, _final_info=ended)
        return eng.observation(), reward, terminated, truncated, info

    def get_attr(self, name: str) -> tuple:
        """A setting of every env (``dt``, ``substeps``, ``u_max``, ``valve``, ``backend``), as
        ``SyncVectorEnv.get_attr``."""
        if name not in ("dt", "substeps", "u_max", "valve", "backend"):
            raise AttributeError(f"the batched antagonist env has no per-env attribute {name!r}")
        return tuple(getattr(self.engine, name) for _ in range(self.num_envs))

    def _info(self, code: np.ndarray) -> dict[str, Any]:
        info = self.engine.info(code)
        everyone = np.ones(self.engine.n, dtype=bool)
        ended = code > 0
        for key in list(info):
            info["_" + key] = everyone
        if ended.any():
            info["_termination_reason"] = ended
        else:
            del info["termination_reason"], info["_termination_reason"]
        return info


class PMAAntagonistEnv(gym.Env):
    """
    ## Description

    Two muscles with the physical force law pull on a pulley of radius r against each other
    (docs/model.md 11): muscle 1 (flexor) shortens as the link angle theta (from hanging down)
    grows, muscle 2 (extensor) stretches. Each muscle has its own valve. The task is to make the
    angle follow theta_d(t) while the pressure sum sigma = p1 + p2 (the co-contraction, twice the
    mean pressure) follows sigma_d(t) = 2 (p0 + p_bar_d(t)) of the scenario's ``Run``. A muscle
    cannot push: a pull the law gives below zero is clamped at zero and flagged in
    ``info["slack"]``.

    ## Action Space

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | valve voltage u1 of muscle 1 | -u_max | u_max | V |
    | 1 | valve voltage u2 of muscle 2 | -u_max | u_max | V |

    `Box(-u_max, u_max, (2,), float32)`; out-of-range actions are clipped, non-finite ones raise
    ``ValueError``.

    ## Observation Space

    `Box(-10, 10, (12,), float32)`, each entry scaled, then bounded to [-10, 10] (NaN -> 0).

    | Num | Observation | Scaling | Unit |
    |-----|-------------|---------|------|
    | 0 | pressure p1 (absolute) | (p1 - 3e5) / 2e5 | Pa |
    | 1 | pressure p2 (absolute) | (p2 - 3e5) / 2e5 | Pa |
    | 2 | angle theta | / 1.5 | rad |
    | 3 | angle rate omega | / 5 | rad/s |
    | 4 | reference theta_d | / 1.5 | rad |
    | 5 | theta_d' | / 5 | rad/s |
    | 6 | theta_d'' | / 50 | rad/s^2 |
    | 7 | theta_d''' | / 500 | rad/s^3 |
    | 8 | reference sigma_d = p1 + p2 | (sigma_d / 2 - 3e5) / 2e5 | Pa |
    | 9 | sigma_d' | / 2e6 | Pa/s |
    | 10 | last voltage u1 | u1 / u_max | V |
    | 11 | last voltage u2 | u2 / u_max | V |

    ## Rewards

    -(w_e (e_theta/s_theta)^2 + w_c (e_sigma/s_sigma)^2 + w_u |u/u_max|^2) per step with the errors
    e_theta = theta - theta_d, e_sigma = p1 + p2 - sigma_d after the step and |u/u_max|^2 the sum
    over both valves; defaults w_e = 1, w_c = 0.1, w_u = 0.01, s_theta = 0.01 rad, s_sigma = 0.2 bar.
    A step that ends the episode early gives -termination_penalty (default 100) instead.

    ## Starting State

    On the run's reference at rest or in motion (theta_d(0), theta_d'(0)) with the pressures of
    the flat parametrisation (J16), or ``options["state"] = (theta, omega, p1, p2)``.

    ## Episode End

    Terminated when the angle leaves the muscles' working range (``antagonist.angle_range``,
    reason ``"angle_range"``), a pressure is not above zero (``"pressure_range"``) or the state is
    not finite (``"non_finite"``); truncated at the run's duration.

    ## Arguments

    ``scenario``: a catalogue name of ``pma_gym.scenarios.antagonist`` (default
    ``"antagonist-step"``), ``"random"`` (``sample_run`` drawing from the env's seeded
    ``np_random``) or a ``Run``. ``valve``: ``"physical"`` (default) or ``"thesis"``;
    ``force_law``: ``"physical"`` only (the thesis law is refused: the pair has negative stiffness
    with it); ``friction``: None (the run's own law), ``"viscous"`` or ``"karnopp"`` (J9); ``dt``,
    ``substeps``, ``u_max``; ``params`` (``PMAParams``), ``joint`` (``AntagonistParams``);
    ``weights`` = (w_e, w_c, w_u), ``scales`` = (s_theta, s_sigma), ``termination_penalty``;
    ``backend``: ``"auto"`` (default: numba where installed), ``"numba"`` or ``"numpy"`` for the
    integrator step (the same numbers to rounding). ``reset(options={"scenario": ..., "state": ...})``.

    ``info``: t, theta, omega, p1, p2, theta_dd (the plant's angular acceleration, zero in stick),
    theta_ref (theta_d and three derivatives), sigma_ref (sigma_d, sigma_d'), u, slack (both
    muscles), termination_reason (None while running), scenario, plant_params (the ``PMAParams``
    and ``AntagonistParams`` acting now).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(self, scenario: Any = None, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}; valid are "
                             f"{self.metadata['render_modes']} or None")
        self.engine = AntagonistEngine(1, **kwargs)
        self._scenario = resolve_run(scenario)
        self.render_mode, self.u_max = render_mode, self.engine.u_max
        self.action_space, self.observation_space = _spaces(self.u_max)
        self._renderer: Any = None
        self._started = False
        self._params_of: Any = None  # the engine's parameters that ``_plant_params`` shows
        self._plant_params: tuple = ()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=check_seed(seed))
        _, options = check_options(options, 1, batched=False, state_names=KIND.state_names)
        scenario = resolve_run(options["scenario"]) if "scenario" in options else self._scenario
        state = options.get("state")
        self.engine.reset(np.array([0]), [scenario], [self.np_random],
                          None if state is None else [check_state(state)])
        self._started = True
        return self.engine.observation()[0], self._info(np.zeros(1, dtype=np.int64))

    def step(self, action: Any):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        u = one_action(action, self.u_max, KIND.action_size)[None]
        reward, code = self.engine.step(u, np.ones(1, dtype=bool))
        terminated = bool(code[0] > 0)
        truncated = bool(self.engine.truncated()[0]) and not terminated
        obs, info = self.engine.observation()[0], self._info(code)
        if self.render_mode == "human":
            self.render()
        return obs, float(reward[0]), terminated, truncated, info

    def _info(self, code: np.ndarray) -> dict[str, Any]:
        out = {k: (v if k == "plant_params" else v[0]) for k, v in self.engine.info(code).items()}
        for k in ("t", "theta", "omega", "p1", "p2", "theta_dd"):
            out[k] = float(out[k])
        if self._params_of is not out["plant_params"][0]:  # the batch of one's fields as numbers
            self._params_of = out["plant_params"][0]
            self._plant_params = tuple(_scalars(p) for p in out["plant_params"])
        out["plant_params"] = self._plant_params
        return out

    @property
    def state(self) -> tuple[float, float, float, float]:
        """(theta, omega, p1, p2) now."""
        e = self.engine
        return float(e.theta[0]), float(e.omega[0]), float(e.p1[0]), float(e.p2[0])

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: give render_mode='rgb_array' or 'human'")
            return None
        from pma_gym.envs.antagonist_render import AntagonistRenderer

        if self._renderer is None:
            self._renderer = AntagonistRenderer(self.render_mode)
        return self._renderer.draw(self)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
