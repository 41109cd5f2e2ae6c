"""The policy protocol shared by classical controllers and trained agents.

Evaluation code (``pma_gym.rollout``, the reproduction, the benchmark) treats every policy alike:
``reset`` at the start of an episode, then ``act(obs, info) -> action`` each control step, with
the env's observation and its ``info`` dict (the physical truth that classical controllers use).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Policy(Protocol):
    """Anything with ``reset(env)`` and ``act(obs, info) -> np.ndarray`` (shape (1,), volts)."""

    #: control period the policy acts at [s]; ``None`` means every env step
    control_period: float | None

    def reset(self, env: Any = None) -> None: ...

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray: ...


class ConstantPolicy:
    """Holds one voltage: the open-loop experiments of thesis section 4.4."""

    control_period: float | None = None

    def __init__(self, u: float = 0.0) -> None:
        self.u = float(u)

    def reset(self, env: Any = None) -> None:
        pass

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        return np.array([self.u], dtype=np.float32)
