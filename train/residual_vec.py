"""The residual agent's batched env: ``ResidualVecEnv``, an SB3 ``VecEnv`` over one batched
``PMAVectorEnv`` at the plant's step, with the nominal controller's ``act_batch`` (the rule:
``train.residual``). Its own module, so that the rule imports without SB3."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from pma_gym.envs.batch_info import take_info
from pma_gym.envs.sb3 import PMASB3VecEnv, batched_env
from train.residual import NominalVoltages, ResidualRule, nominal_controller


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
        self.rule, self.hold = rule, int(hold)
        self.controller = NominalVoltages(controller, rule)
        self.u_max = float(venv.u_max)
        self.period = self.hold * float(venv.dt)
        self.observation_space = rule.observation_space(venv.single_observation_space)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self._c = np.zeros(self.num_envs)
        self._u_nom = np.zeros(self.num_envs)
        self._du: Any = 0.0
        self._u_last = np.full(self.num_envs, np.nan)  # the last U applied (NaN at an episode's start)

    def _augment(self, obs: np.ndarray, nominal: tuple, c: np.ndarray) -> np.ndarray:
        extra = self.rule.extra_obs(nominal[0], c, self.u_max, nominal[1])
        return np.column_stack([obs, *extra]).astype(np.float32)

    def reset(self) -> np.ndarray:
        obs = super().reset()
        self.controller.reset(self.venv)
        self._c[:] = 0.0
        self._u_last[:] = np.nan
        self._u_nom, self._du = self.controller.act_batch(obs, self.last_info)
        return self._augment(obs, (self._u_nom, self._du), self._c)

    def _plant_step(self, a: np.ndarray) -> tuple:
        n = self.num_envs
        c = self.rule.next_correction(self._c, a.reshape(n).astype(float), self.period)
        charge = self.rule.change_charge(self._c, c)
        done, term, trunc = (np.zeros(n, dtype=bool) for _ in range(3))
        total, count, tv = np.zeros(n), np.zeros(n), np.zeros(n)
        final_obs = np.full(n, None, dtype=object)
        reasons = np.full(n, None, dtype=object)
        u_nom, du = self._u_nom, self._du
        for _ in range(self.hold):
            # float32, as the single env's action space holds the voltage (ResidualWrapper)
            u = np.clip(self.rule.voltage(u_nom, c, du), -self.u_max, self.u_max)
            u = u.astype(np.float32).reshape(n, 1)
            obs, r, te, tr, info = self.venv.step(u)
            live = ~done
            total += np.where(live, r, 0.0)
            step_tv = np.abs(u[:, 0] - self._u_last)
            tv += np.where(live & ~np.isnan(step_tv), step_tv, 0.0)
            self._u_last = np.where(live, u[:, 0], np.nan)  # after an end the next episode starts afresh
            count += live
            ended = (te | tr) & live
            if ended.any():
                ix = np.flatnonzero(ended)
                fin = take_info(info["final_info"], ix)
                last = np.stack([info["final_obs"][i] for i in ix])
                with np.errstate(all="ignore"):  # a non-finite final state: its voltage counts as 0
                    aug = self._augment(last, self.controller.act_batch(last, fin), c[ix])
                for j, i in enumerate(ix):
                    final_obs[i] = aug[j]
                if "termination_reason" in fin:
                    reasons[ix] = fin["termination_reason"]
                term |= te & live
                trunc |= tr & live
                done |= ended
                c = np.where(ended, 0.0, c)  # the next episode starts without a correction
            u_nom, du = self.controller.act_batch(obs, info)
        self._c, self._u_nom, self._du = c, u_nom, du
        out = {"final_obs": final_obs, "final_info": {"termination_reason": reasons}}
        for key in self.info_keys:
            out[key] = info[key]
        reward = total / count - charge - self.rule.tv_charge(tv, self.u_max)
        return self._augment(obs, (u_nom, du), c), reward, term, trunc, out
