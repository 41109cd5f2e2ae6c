"""Smooth-voltage action parametrisations of the plain agent (hyperparameter ``smooth``).

A plain agent's action ``a`` in [-1, 1] sets the voltage directly (``U = a * u_max``), and a
network that may change its output by any amount every control period learns to chatter or to
switch between the rails on a set point: no valve survives that. With ``smooth`` set, the action
moves the command ``v = U / u_max`` instead, one control period at a time:

* ``kind: rate`` (rate-limited, incremental): ``v_k = clip(v_{k-1} + rate * d(a), -1, 1)`` with
  ``d(a) = sign(a) * max(|a| - dead_band, 0) / (1 - dead_band)``: at most ``rate`` (in units of
  u_max) per control period, and no change at all for ``|a| <= dead_band``, so that a policy whose
  output hovers near zero on a set point holds its voltage exactly;
* ``kind: slew`` (a rate-limited target with a dead band on the change): the action is the voltage
  the agent wants, as for a plain agent, and the command follows it by at most ``rate`` per
  control period, ``v_k = v_{k-1} + clip(a - v_{k-1}, -rate, rate)``, and not at all while
  ``|a - v_{k-1}| <= dead_band``; so an agent trained on plain actions keeps their meaning;
* ``kind: lowpass``: ``v_k = v_{k-1} + alpha * (a - v_{k-1})``, a first-order filter of the agent's
  output with ``alpha = 1 - exp(-2 pi cutoff T)`` (``T`` the control period): the discrete
  step response of a low pass of ``cutoff`` Hz.

``tv_weight`` charges ``tv_weight * |v_k - v_{k-1}|`` (the voltage's total variation per u_max) in
the training reward and the episode returns. The command starts at 0 V, as the envs' own last
action does at a reset, so the observation's ``last_action`` entry is the command the next action
moves: the policy sees the state of the rule.

``SmoothStep`` holds that state for N envs; training wraps its vector envs in ``SmoothVecEnv`` and
``train.agent.AgentPolicy`` replays the same ``SmoothStep`` from the agent's ``config.yml``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

KINDS = ("rate", "slew", "lowpass")


@dataclass(frozen=True)
class SmoothRule:
    """The settings of ``smooth`` (see the module docstring); ``from_config`` checks them."""

    kind: str = "rate"
    rate: float = 0.1
    dead_band: float = 0.0
    cutoff: float = 2.0
    tv_weight: float = 0.0

    @classmethod
    def from_config(cls, cfg: dict[str, Any]) -> SmoothRule:
        if not isinstance(cfg, dict):
            raise ValueError(f"smooth = {cfg!r} is not allowed; give a mapping such as "
                             "{kind: rate, rate: 0.1, dead_band: 0.2}")
        unknown = sorted(set(cfg) - set(cls.__dataclass_fields__))
        if unknown:
            raise ValueError(f"smooth: unknown keys {unknown}; valid are {sorted(cls.__dataclass_fields__)}")
        rule = cls(**cfg)
        if rule.kind not in KINDS:
            raise ValueError(f"smooth.kind = {rule.kind!r} is not allowed; valid are {list(KINDS)}")
        checks = {"rate": (lambda x: 0.0 < x <= 2.0, "in (0, 2]"),
                  "dead_band": (lambda x: 0.0 <= x < 1.0, "in [0, 1)"),
                  "cutoff": (lambda x: 0.0 < x < math.inf, "> 0 [Hz]"),
                  "tv_weight": (lambda x: 0.0 <= x < math.inf, ">= 0")}
        for name, (ok, allowed) in checks.items():
            value = getattr(rule, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not ok(value):
                raise ValueError(f"smooth.{name} = {value!r} is not allowed; it must be {allowed}")
        if rule.kind == "lowpass" and rule.dead_band:
            raise ValueError("smooth.dead_band is for kinds 'rate' and 'slew'; the low pass has none")
        return rule


def lowpass_alpha(cutoff: float, period: float) -> float:
    """The first-order filter's gain per step of ``period`` s for a cutoff of ``cutoff`` Hz."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff * period)


def dead_band(a: np.ndarray, width: float) -> np.ndarray:
    """0 for |a| <= width, then linear up to +-1 at a = +-1."""
    return np.sign(a) * np.maximum(np.abs(a) - width, 0.0) / (1.0 - width)


class SmoothStep:
    """The command ``v`` (U / u_max) of ``n`` envs under ``rule``, one ``act`` per control period."""

    def __init__(self, rule: SmoothRule, n: int, period: float) -> None:
        self.rule = rule
        self.alpha = lowpass_alpha(rule.cutoff, period)
        self.v = np.zeros(n)
        self.change = np.zeros(n)  # |v_k - v_{k-1}| of the last act

    def reset(self, mask: Any = None) -> None:
        """Back to 0 V for all envs, or those where ``mask`` (episode ends) is true."""
        if mask is None:
            self.v[:] = 0.0
        else:
            self.v[np.asarray(mask, dtype=bool)] = 0.0

    def act(self, a: np.ndarray) -> np.ndarray:
        """The new commands (n,) for agent actions ``a`` (n,) in [-1, 1]."""
        a = np.clip(np.asarray(a, dtype=float).reshape(self.v.shape), -1.0, 1.0)
        if self.rule.kind == "rate":
            v = np.clip(self.v + self.rule.rate * dead_band(a, self.rule.dead_band), -1.0, 1.0)
        elif self.rule.kind == "slew":
            move = np.clip(a - self.v, -self.rule.rate, self.rule.rate)
            v = np.where(np.abs(a - self.v) > self.rule.dead_band, self.v + move, self.v)
        else:
            v = self.v + self.alpha * (a - self.v)
        self.change = np.abs(v - self.v)
        self.v = v
        return v.copy()

    @property
    def charge(self) -> np.ndarray:
        """The reward's charge for the last act's change of the command."""
        return self.rule.tv_weight * self.change


def smooth_step(hp: dict[str, Any], n: int = 1) -> SmoothStep | None:
    """The ``SmoothStep`` the hyperparameters ``hp`` ask for (``smooth``), None without one."""
    cfg = hp.get("smooth")
    if not cfg:
        return None
    return SmoothStep(SmoothRule.from_config(cfg), n, float(hp.get("control_period", 0.01)))


def smooth_envs(pipe: dict[str, Any], venv: Any, eval_env: Any) -> tuple[Any, Any]:
    """The training and evaluation vector envs under ``SmoothVecEnv`` where ``pipe`` sets ``smooth``."""
    if not pipe.get("smooth"):
        return venv, eval_env
    if pipe.get("residual"):
        raise ValueError("smooth is for plain agents; the residual agent has its own smoothness "
                         "settings (residual: change_weight, tv_weight)")
    if venv.action_space.shape != (1,):  # the rule moves one command per plant
        raise ValueError(f"smooth is for one valve; this env's actions have shape {venv.action_space.shape}")
    return SmoothVecEnv(venv, pipe), SmoothVecEnv(eval_env, pipe)


class SmoothVecEnv(VecEnvWrapper):
    """An SB3 ``VecEnv`` whose actions move the command through ``SmoothStep`` (actions in [-1, 1]
    in and out); the reward less the rule's charge, also in the episode returns (``info["episode"]``)
    that the evaluation callback ranks models by."""

    def __init__(self, venv: Any, pipe: dict[str, Any]) -> None:
        super().__init__(venv)
        self.smooth = smooth_step(pipe, venv.num_envs)
        self.charged = np.zeros(venv.num_envs)  # the charge of each running episode so far

    def reset(self) -> np.ndarray:
        self.smooth.reset()
        self.charged[:] = 0.0
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions).reshape(self.num_envs, -1)[:, 0]
        self.venv.step_async(self.smooth.act(a).reshape(self.num_envs, 1).astype(np.float32))

    def step_wait(self) -> tuple:
        obs, reward, dones, infos = self.venv.step_wait()
        reward = (reward - self.smooth.charge).astype(np.float32)
        self.charged += self.smooth.charge
        for i in np.flatnonzero(dones):
            if "episode" in infos[i]:
                infos[i]["episode"] = {**infos[i]["episode"], "r": infos[i]["episode"]["r"] - self.charged[i]}
        self.charged[dones] = 0.0
        self.smooth.reset(dones)  # autoreset: the next episode starts at 0 V
        return obs, reward, dones, infos
