"""The residual agent's batched env: ``ResidualVecEnv``, an SB3 ``VecEnv`` over one batched
``PMAVectorEnv`` at the plant's step, with the nominal controller's ``act_batch`` (the rule:
``train.residual``). Its own module, so that the rule imports without SB3."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from pma_gym.envs.batch_info import take_info
from pma_gym.envs.sb3 import PMASB3VecEnv, batched_env
from train.residual import NominalVoltages, ResidualRule, ResidualStep, nominal_controller


def make_residual_vec_env(
    env_id: str, n_envs: int, residual: dict, seed: int | None = 0, scenario: Any = None,
    control_period: float = 0.01, env_kwargs: dict | None = None, sim_dt: float = 1e-3,
) -> Any:
    """An SB3 ``VecEnv`` of ``n_envs`` residual-agent envs stepped as one batch (``ResidualVecEnv``):
    what ``make_vec_env`` over ``train.wrappers.make_env(..., residual=...)`` gives, on the batched
    env. ``seed``: env i is seeded ``seed + i`` at the first reset."""
    from pma_gym.validation import steps_per_period

    hold = steps_per_period("control_period", control_period, sim_dt)
    venv = batched_env(env_id, n_envs, scenario, env_kwargs, dt=float(sim_dt), substeps=1)
    out = ResidualVecEnv(venv, nominal_controller(venv.kind.name, residual.get("nominal")),
                         ResidualRule.from_config(residual), hold)
    if seed is not None:
        out.seed(seed)
    return out


class ResidualVecEnv(PMASB3VecEnv):
    """The residual agent on one batched env at the plant's step: each agent step holds the
    correction for ``hold`` plant steps while the nominal controller acts at every one
    (``act_batch``), and returns the mean of their rewards, as ``ResidualWrapper`` does.

    A plant whose episode ends inside the hold reports the end in that agent step, and its
    rewards after the end are not counted. It starts its next episode at once with no
    correction and runs the rest of the hold on the nominal controller alone, so that
    episode's first observation comes a few plant steps after its start.
    """

    def __init__(self, venv: Any, controller: Any, rule: ResidualRule, hold: int) -> None:
        super().__init__(venv, rescale_action=False)
        self.rule = rule
        self.controller = NominalVoltages(controller, rule)
        self.agent_step = ResidualStep(rule, self.num_envs, float(venv.u_max), hold, float(venv.dt))
        self.observation_space = rule.observation_space(venv.single_observation_space)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self._u_nom = np.zeros(self.num_envs)
        self._du: Any = 0.0

    def reset(self) -> np.ndarray:
        obs = super().reset()
        self.controller.reset(self.venv)
        self.agent_step.end()
        self._u_nom, self._du = self.controller.act_batch(obs, self.last_info)
        return self.agent_step.observe(obs, self._u_nom, self._du)

    def _plant_step(self, a: np.ndarray) -> tuple:
        n, step = self.num_envs, self.agent_step
        step.act(a)
        done, term, trunc = (np.zeros(n, dtype=bool) for _ in range(3))
        total, count = np.zeros(n), np.zeros(n)
        final_obs = np.full(n, None, dtype=object)
        reasons = np.full(n, None, dtype=object)
        u_nom, du = self._u_nom, self._du
        for _ in range(step.hold):
            obs, r, te, tr, info = self.venv.step(step.voltage(u_nom, du).reshape(n, 1))
            live = ~done
            total += np.where(live, r, 0.0)
            count += live
            ended = (te | tr) & live
            if ended.any():
                ix = np.flatnonzero(ended)
                fin = take_info(info["final_info"], ix)
                last = np.stack([info["final_obs"][i] for i in ix])
                with np.errstate(all="ignore"):  # a non-finite final state: its voltage counts as 0
                    aug = step.observe(last, *self.controller.act_batch(last, fin), rows=ix)
                for j, i in enumerate(ix):
                    final_obs[i] = aug[j]
                if "termination_reason" in fin:
                    reasons[ix] = fin["termination_reason"]
                term |= te & live
                trunc |= tr & live
                done |= ended
                step.end(ix)  # the next episode starts without a correction
            u_nom, du = self.controller.act_batch(obs, info)
        self._u_nom, self._du = u_nom, du
        out = {"final_obs": final_obs, "final_info": {"termination_reason": reasons}}
        for key in self.info_keys:
            out[key] = info[key]
        return step.observe(obs, u_nom, du), step.reward(total / count), term, trunc, out
