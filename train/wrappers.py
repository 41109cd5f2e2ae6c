"""Wrappers between the PMA envs and SB3.

* ``ResidualWrapper``: the residual agent on one env (``train.residual``: the nominal flatness
  controller at the inner env's 1 ms step plus the agent's correction, held for ``hold`` inner
  steps, so RL learns only the correction at a coarser control period).
* ``make_env``: the whole single-env stack used for training, evaluation and benchmarking.

The same ``train.residual.ResidualRule`` runs in training (here and in the batched
``ResidualVecEnv``) and in ``train.agent``, so a trained residual agent sees at benchmark time
exactly what it saw in training.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pma_gym.validation import steps_per_period
from train.residual import NominalVoltages, ResidualRule, nominal_controller


class ResidualWrapper(gym.Wrapper):
    """The residual agent on one env (``train.residual``): U = clip(U_nominal + c, +-u_max) with the
    correction ``c`` set by the agent's action through ``rule`` and held ``hold`` env steps.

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
        self.hold = int(hold)
        self.rule = rule or ResidualRule()
        self.controller = NominalVoltages(controller, self.rule)
        self.u_max = float(env.unwrapped.u_max)
        self.period = self.hold * float(env.unwrapped.dt)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self.observation_space = self.rule.observation_space(env.observation_space)
        self._u_nom, self._du, self._c = 0.0, 0.0, 0.0
        self._u_last: float | None = None  # the last U applied (None at an episode's start)

    def _augment(self, obs: np.ndarray, info: dict) -> np.ndarray:
        with np.errstate(invalid="ignore"):  # NaN only at a non-finite final state: read as 0 V
            self._u_nom, self._du = self.controller.act(obs, info)
        extra = self.rule.extra_obs(self._u_nom, self._c, self.u_max, self._du)
        return np.append(obs, extra).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.controller.reset(self.env.unwrapped)
        self._c, self._u_last = 0.0, None
        return self._augment(obs, info), info

    def step(self, action: Any):
        a = float(np.asarray(action, dtype=float).reshape(-1)[0])
        c = float(self.rule.next_correction(self._c, a, self.period))
        charge, self._c = float(self.rule.change_charge(self._c, c)), c
        total, n, tv = 0.0, 0, 0.0
        for _ in range(self.hold):
            u = np.clip(self.rule.voltage(self._u_nom, self._c, self._du), -self.u_max, self.u_max)
            u = np.array([u], dtype=np.float32)
            tv += 0.0 if self._u_last is None else abs(float(u[0]) - self._u_last)
            self._u_last = float(u[0])
            obs, r, terminated, truncated, info = self.env.step(u)
            out = self._augment(obs, info)  # the controller acts once per inner (1 ms) step
            total, n = total + r, n + 1
            if terminated or truncated:
                break
        reward = total / n - charge - float(self.rule.tv_charge(tv, self.u_max))
        return out, reward, terminated, truncated, info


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
        one = np.ones(1, dtype=np.float32)
        return gym.wrappers.RescaleAction(env, -one, one)
    env = gym.make(env_id, scenario=scenario, dt=sim_dt, substeps=1, **kw)
    ctrl = nominal_controller(env.unwrapped.plant_kind, residual.get("nominal"))
    return ResidualWrapper(env, ctrl, hold=hold, rule=ResidualRule.from_config(residual))
