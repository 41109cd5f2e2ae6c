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

from pma_gym.envs.antagonist_engine import OBS_NAMES, AntagonistEngine, check_state, resolve_run
from pma_gym.envs.base import check_seed
from pma_gym.envs.rules import OBS_BOUND
from pma_gym.validation import check_positive

_OPTIONS = ("scenario", "state")


def _spaces(u_max: float) -> tuple[spaces.Box, spaces.Box]:
    """(action, observation) spaces of one plant: two voltages, ``len(OBS_NAMES)`` scaled entries."""
    return (spaces.Box(-u_max, u_max, (2,), dtype=np.float32),
            spaces.Box(-OBS_BOUND, OBS_BOUND, (len(OBS_NAMES),), dtype=np.float32))


def _voltages(action: Any, n: int, u_max: float) -> np.ndarray:
    """The actions as (n, 2) voltages, clipped into [-u_max, u_max]; a wrong shape or a non-finite
    value is a ``ValueError`` naming it."""
    try:
        a = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        a = np.empty(0)
    allowed = f"two finite voltages per env (shape ({n}, 2){' or (2,)' if n == 1 else ''}) in " \
              f"[-{u_max:g}, {u_max:g}] V (out-of-range values are clipped)"
    if a.size != 2 * n:
        raise ValueError(f"action {action!r} of shape {np.shape(action)} is not allowed; "
                         f"it must be {allowed}")
    a = a.reshape(n, 2)
    if not np.all(np.isfinite(a)):
        bad = a[~np.isfinite(a)]
        raise ValueError(f"action {action!r} holds the non-finite value(s) {bad.tolist()}; "
                         f"it must be {allowed}")
    return np.clip(a, -u_max, u_max)


def _check_options(options: dict | None) -> dict:
    options = dict(options or {})
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; valid are {list(_OPTIONS)}")
    return options


def _scalars(params: Any) -> Any:
    """A parameter object of a batch of one with its array fields as plain numbers."""
    arrays = {f.name: float(np.ravel(getattr(params, f.name))[0]) for f in dataclasses.fields(params)
              if f.init and np.ndim(getattr(params, f.name)) > 0}
    return params.with_changes(**arrays) if arrays else params


class PMAAntagonistVectorEnv(VectorEnv):
    """N antagonistic joints as one ``gymnasium.vector.VectorEnv`` (see ``PMAAntagonistEnv``).

    Args:
        num_envs: number of plants N.
        scenario: one scenario (catalogue name, ``"random"`` or a ``Run``) for all envs, or N of them.
        autoreset_mode: ``"next_step"`` only (as ``SyncVectorEnv``'s default): an env that ended
            resets on the next step, which returns its reset observation, reward 0 and no end.
        **kwargs: the single env's plant and reward arguments (valve, force_law, friction, dt,
            substeps, u_max, params, joint, weights, scales, termination_penalty, backend).

    ``reset(seed=s)`` seeds env i with ``s + i``, so env i reproduces a single env reset with seed
    ``s + i``; ``options`` as the single env's, where ``scenario`` and ``state`` may also be lists
    with one entry per env. ``info`` is a dict of arrays over the envs with gymnasium's ``_key``
    masks; ``termination_reason`` is present (masked) only where an env ended early.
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
        if autoreset_mode not in (AutoresetMode.NEXT_STEP, "next_step"):
            raise ValueError(f"autoreset_mode = {autoreset_mode!r} is not allowed; only 'next_step' is")
        self.engine = AntagonistEngine(n, **kwargs)
        self._scenarios = [resolve_run(s) for s in self._per_env(scenario, "scenario")]
        self.num_envs, self.render_mode, self.u_max = n, None, self.engine.u_max
        self.metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
        self.single_action_space, self.single_observation_space = _spaces(self.u_max)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False

    def _per_env(self, value: Any, name: str) -> list[Any]:
        """One entry per env: a list of N, or the same value for all (a state of four numbers)."""
        n = self.engine.n
        one_state = name == "state" and np.ndim(value) == 1
        if isinstance(value, (list, tuple, np.ndarray)) and not one_state:
            if len(value) != n:
                raise ValueError(f"{name} has {len(value)} entries; it must have num_envs = {n}")
            return list(value)
        return [value] * n

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        options, n = _check_options(options), self.engine.n
        if isinstance(seed, (list, tuple, np.ndarray)):
            seeds = [check_seed(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(f"seed has {len(seeds)} entries; it must be an int, None or num_envs = {n}")
        else:
            first = check_seed(seed)
            seeds = [None if first is None else first + i for i in range(n)]
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        scenarios = self._scenarios
        if "scenario" in options:
            scenarios = [resolve_run(s) for s in self._per_env(options["scenario"], "scenario")]
        states = None
        if options.get("state") is not None:
            states = [check_state(s) for s in self._per_env(options["state"], "state")]
        self.engine.reset(np.arange(n), scenarios, self._rngs, states)
        self._autoreset[:] = False
        self._started = True
        return self.engine.observation(), self._info(np.zeros(n, dtype=np.int64))

    def step(self, actions: Any):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        eng = self.engine
        u = _voltages(actions, eng.n, self.u_max)
        resetting = self._autoreset.copy()
        if resetting.any():
            rows = np.flatnonzero(resetting)
            eng.reset(rows, [self._scenarios[i] for i in rows], [self._rngs[i] for i in rows])
            u[rows] = 0.0
        reward, code = eng.step(u, ~resetting)
        terminated = code > 0
        truncated = eng.truncated() & ~terminated & ~resetting
        self._autoreset = terminated | truncated
        return eng.observation(), reward, terminated, truncated, self._info(code)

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
        options = _check_options(options)
        scenario = resolve_run(options["scenario"]) if "scenario" in options else self._scenario
        state = options.get("state")
        self.engine.reset(np.array([0]), [scenario], [self.np_random],
                          None if state is None else [check_state(state)])
        self._started = True
        return self.engine.observation()[0], self._info(np.zeros(1, dtype=np.int64))

    def step(self, action: Any):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        reward, code = self.engine.step(_voltages(action, 1, self.u_max), np.ones(1, dtype=bool))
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
