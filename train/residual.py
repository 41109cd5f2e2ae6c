"""The residual agent's rule (its batched env: ``train.residual_vec``).

A residual agent adds a correction ``c`` [V] to the voltage of the nominal flatness controller,
U = clip(U_nominal + c, +-u_max). The controller acts at the plant's 1 ms step; the agent acts once
per control period and its correction is held in between. ``ResidualRule`` says how an action
a in [-1, 1] sets the correction, and is the one rule used in training (``train.residual_vec``,
``train.wrappers.ResidualWrapper`` on single envs) and at benchmark time (``train.agent``):

* ``rate`` absent (the first design): the action is the correction, c = scale * a; with a
  ``band`` [V] the held correction moves to scale * a only where that differs from it by more than
  the band (hysteresis), so small wanderings of the policy's output leave U alone;
* ``rate`` [V/s] given: the action moves the correction, c <- clip(c + rate * period * d(a),
  +-scale), where d(a) is zero for |a| <= ``deadband`` and rises linearly to +-1 at |a| = 1. The
  correction then changes only where the agent pushes it past the deadband, so a policy that holds
  still on a constant set point adds no jitter to U.

With a rate or a band the observation gains c / scale, which is then part of the agent's state.

``change_weight`` charges the agent for moving its correction: the training reward of an agent step
is the mean of the plant's rewards over the hold minus change_weight * |c_new - c| / scale. The
charge is the correction's total variation, the measure of a jittery voltage, so a change has to
pay for itself in tracking error; dithering (a correction that moves every step) never does.

Either way the observation gains U_nominal / u_max.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

KEYS = ("scale", "nominal", "rate", "deadband", "band", "change_weight")


@dataclass(frozen=True)
class ResidualRule:
    """How the agent's action sets the correction added to the nominal controller's voltage."""

    scale: float = 2.0  # V: the correction's bound (direct: the action's full scale)
    rate: float | None = None  # V/s: the action moves the correction at up to this rate
    deadband: float = 0.0  # |a| up to this holds the correction (rate rule only)
    band: float = 0.0  # V: the direct rule keeps the correction while scale*a is this close to it
    change_weight: float = 0.0  # training reward charge per unit |change of c| / scale

    def __post_init__(self) -> None:
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"residual scale = {self.scale!r} V is not allowed; it must be a positive "
                             "number")
        if self.rate is not None and not (np.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"residual rate = {self.rate!r} V/s is not allowed; it must be a positive "
                             "number, or absent for a direct correction")
        if not (0.0 <= self.deadband < 1.0):
            raise ValueError(f"residual deadband = {self.deadband!r} is not allowed; it must be in [0, 1)")
        if self.deadband and self.rate is None:
            raise ValueError("residual deadband needs a rate (the deadband holds a rate correction)")
        if not (0.0 <= self.band < 2 * self.scale):
            raise ValueError(f"residual band = {self.band!r} V is not allowed; it must be in [0, 2*scale)")
        if self.band and self.rate is not None:
            raise ValueError("residual band is for the direct rule; a rate rule holds with its deadband")
        if not (np.isfinite(self.change_weight) and self.change_weight >= 0):
            raise ValueError(f"residual change_weight = {self.change_weight!r} is not allowed; it must be a "
                             "number >= 0")

    @classmethod
    def from_config(cls, residual: dict | None) -> ResidualRule:
        """The rule of a ``residual`` hyperparameter mapping (keys ``KEYS``; ``nominal`` is the
        controller's knowledge and is not part of the rule)."""
        residual = dict(residual or {})
        unknown = sorted(set(residual) - set(KEYS))
        if unknown:
            raise ValueError(f"residual settings {unknown} are not allowed; valid keys are {list(KEYS)}")
        rate = residual.get("rate")
        return cls(scale=float(residual.get("scale", 2.0)), rate=None if rate is None else float(rate),
                   deadband=float(residual.get("deadband", 0.0)), band=float(residual.get("band", 0.0)),
                   change_weight=float(residual.get("change_weight", 0.0)))

    @property
    def n_extra(self) -> int:
        """Entries the rule adds to the plant's observation."""
        return 1 if self.rate is None and not self.band else 2

    def next_correction(self, c: Any, a: Any, period: float) -> Any:
        """The correction [V] held for the next control period, from the held one ``c`` and the
        action ``a`` (clipped to [-1, 1]); any batch shape."""
        a = np.clip(a, -1.0, 1.0)
        if self.rate is None:
            target = self.scale * a
            return target if not self.band else np.where(np.abs(target - c) > self.band, target, c)
        push = np.maximum(np.abs(a) - self.deadband, 0.0) / (1.0 - self.deadband)
        return np.clip(c + np.sign(a) * push * self.rate * period, -self.scale, self.scale)

    def change_charge(self, c_old: Any, c_new: Any) -> Any:
        """What moving the correction from ``c_old`` to ``c_new`` costs in training reward."""
        return self.change_weight * np.abs(np.asarray(c_new) - c_old) / self.scale

    def observation_space(self, inner: spaces.Box) -> spaces.Box:
        """The plant's observation space with the rule's entries (in [-1, 1]) appended."""
        k = self.n_extra
        return spaces.Box(np.append(inner.low, -np.ones(k)).astype(np.float32),
                          np.append(inner.high, np.ones(k)).astype(np.float32), dtype=np.float32)

    def extra_obs(self, u_nom: Any, c: Any, u_max: float) -> list:
        """The entries appended to the observation: U_nominal / u_max (and c / scale)."""
        extra = [np.asarray(u_nom, dtype=float) / u_max]
        if self.n_extra == 2:
            extra.append(np.asarray(c, dtype=float) / self.scale)
        return extra


def nominal_voltage(u: Any, u_max: float) -> Any:
    """The nominal controller's voltage as the agent sees and adds to it: clipped to +-u_max, NaN
    (only at a non-finite terminal state) read as 0."""
    return np.clip(np.nan_to_num(np.asarray(u, dtype=float)), -u_max, u_max)


def nominal_controller(plant: str, nominal: dict | None) -> Any:
    """The ``nominal`` flatness controller the residual agent corrects (thesis chapter 5)."""
    from baselines import FlatnessController
    from pma_gym.params import PMAParams

    return FlatnessController(plant=plant, knowledge="nominal", params=PMAParams(**(nominal or {})))
