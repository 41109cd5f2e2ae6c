"""Wrappers between the PMA envs and SB3.

* ``ResidualWrapper``: the residual agent on one env (``train.residual``: the nominal flatness
  controller at the inner env's 1 ms step plus the agent's correction, held for ``hold`` inner
  steps, so RL learns only the correction at a coarser control period).
* ``make_env``: the whole single-env stack used for training, evaluation and benchmarking.

The same ``train.residual.ResidualStep`` runs in training (here and in the batched
``ResidualVecEnv``) and in ``train.agent``, so a trained residual agent sees at benchmark time
exactly what it saw in training.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pma_gym.validation import steps_per_period
from train.residual import NominalVoltages, ResidualRule, ResidualStep, nominal_controller


class ResidualWrapper(gym.Wrapper):
    """The residual agent on one env (``train.residual``): U = clip(U_nominal + c, +-u_max) with the
    correction ``c`` set by the agent's action through ``rule`` and held ``hold`` env steps
    (``train.residual.ResidualStep`` with one plant).

    The reward is the mean of the inner env's rewards over the held steps (so its scale matches
    an env whose step is the control period), less the rule's charge for moving the correction; an
    episode ends when the inner one does.
    """

    def __init__(
        self, env: gym.Env, controller: Any, hold: int = 10, rule: ResidualRule | None = None
    ) -> None:
        super().__init__(env)
        if not (isinstance(hold, int) and hold >= 1):
            raise ValueError(f"hold = {hold!r} is not allowed; it must be an integer >= 1")
        self.rule = rule or ResidualRule()
        self.controller = NominalVoltages(controller, self.rule)
        inner = env.unwrapped
        self.agent_step = ResidualStep(self.rule, 1, float(inner.u_max), hold, float(inner.dt))
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self.observation_space = self.rule.observation_space(env.observation_space)
        self._u_nom, self._du = 0.0, 0.0

    def _augment(self, obs: np.ndarray, info: dict) -> np.ndarray:
        with np.errstate(invalid="ignore"):  # NaN only at a non-finite final state: read as 0 V
            self._u_nom, self._du = self.controller.act(obs, info)
        return self.agent_step.observe(np.asarray(obs)[None], self._u_nom, self._du)[0]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.controller.reset(self.env.unwrapped)
        self.agent_step.end()
        return self._augment(obs, info), info

    def step(self, action: Any):
        self.agent_step.act(np.asarray(action, dtype=float).reshape(-1)[:1])
        total, n = 0.0, 0
        for _ in range(self.agent_step.hold):
            u = self.agent_step.voltage(self._u_nom, self._du)
            obs, r, terminated, truncated, info = self.env.step(u)
            out = self._augment(obs, info)  # the controller acts once per inner (1 ms) step
            total, n = total + r, n + 1
            if terminated or truncated:
                break
        return out, float(self.agent_step.reward(total / n)[0]), terminated, truncated, info


def make_env(
    env_id: str,
    scenario: Any,
    control_period: float = 0.01,
    residual: dict | None = None,
    env_kwargs: dict | None = None,
    sim_dt: float = 1e-3,
) -> gym.Env:
    """One env for an agent: actions in [-1, 1], one agent step per ``control_period`` seconds.

    Plain agents: the env's ``dt`` is the control period and ``substeps`` keep the integration at
    ``sim_dt``; the action is rescaled from [-1, 1] to ±u_max (gymnasium ``RescaleAction``).
    Residual agents (``residual = {"scale": V, "nominal": {param: value}}`` and the other settings of
    ``train.residual.ResidualRule``): a ``sim_dt`` env under ``ResidualWrapper``.
    """
    import pma_gym  # noqa: F401 - registers the env ids

    hold = steps_per_period("control_period", control_period, sim_dt)
    kw = dict(env_kwargs or {})
    if residual is None:
        env = gym.make(env_id, scenario=scenario, dt=control_period, substeps=hold, **kw)
        one = np.ones(env.action_space.shape, dtype=np.float32)  # one entry per valve
        return gym.wrappers.RescaleAction(env, -one, one)
    env = gym.make(env_id, scenario=scenario, dt=sim_dt, substeps=1, **kw)
    ctrl = nominal_controller(env.unwrapped.plant_kind, residual.get("nominal"))
    return ResidualWrapper(env, ctrl, hold=hold, rule=ResidualRule.from_config(residual))
