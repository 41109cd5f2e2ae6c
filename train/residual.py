"""The residual agent's rule (its batched env: ``train.residual_vec``).

A residual agent adds a correction ``c`` [V] to the voltage of the nominal flatness controller,
U = clip(U_nominal + c, +-u_max). The controller acts at the plant's 1 ms step; the agent acts once
per control period and its correction is held in between. ``ResidualRule`` says how an action
a in [-1, 1] sets the correction; ``ResidualStep`` holds it over the control period and charges
it in the reward, batch-first. Both are the ones used in training (``train.residual_vec``,
``train.wrappers.ResidualWrapper`` on single envs) and at benchmark time (``train.agent``):

* ``rate`` absent: the action is the correction, c = scale * a; with a
  ``band`` [V] the held correction moves to scale * a only where that differs from it by more than
  the band (hysteresis), so small wanderings of the policy's output leave U alone;
* ``rate`` [V/s] given: the action moves the correction, c <- clip(c + rate * period * d(a),
  +-scale; [0, scale] with a basis), where d(a) is zero for |a| <= ``deadband`` and rises
  linearly to +-1 at |a| = 1. The correction then changes only where the agent pushes it past the
  deadband, so a policy that holds still on a constant set point adds no jitter to U.

With a rate or a band the observation gains c / scale, which is then part of the agent's state.

``basis`` (a triple pole, 1/s) makes the correction a blend weight instead of a voltage: a second
flatness controller with the same (nominal) knowledge and these faster poles acts beside the
nominal one, and U = U_nominal + (c / scale) * (U_basis - U_nominal), recomputed at every plant
step while c is held. c = 0 is the nominal controller, c = scale the faster one, and c stays in
[0, scale] (the direct rule: c = scale * (a + 1) / 2). A fixed fast pole
tracks a moving reference far better but chatters in stick on a constant set point; the blend lets
the agent choose between them from the state. The observation then gains (U_basis - U_nominal) /
u_max and c / scale.

``change_weight`` charges the agent for moving its correction: the training reward of an agent step
is the mean of the plant's rewards over the hold minus change_weight * |c_new - c| / scale. The
charge is the correction's total variation, the measure of a jittery voltage, so a change has to
pay for itself in tracking error; dithering (a correction that moves every step) never does.
``tv_weight`` charges the voltage itself: tv_weight * (total variation of U over the hold) / u_max,
the first U of an episode free. With a basis it is what makes the faster controller's chatter in
stick cost something, where the squared tracking error of a held load hardly differs.

Either way the observation gains U_nominal / u_max.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

KEYS = ("scale", "nominal", "rate", "deadband", "band", "change_weight", "basis", "tv_weight")


@dataclass(frozen=True)
class ResidualRule:
    """How the agent's action sets the correction added to the nominal controller's voltage."""

    scale: float = 2.0  # V: the correction's bound (direct: the action's full scale)
    rate: float | None = None  # V/s: the action moves the correction at up to this rate
    deadband: float = 0.0  # |a| up to this holds the correction (rate rule only)
    band: float = 0.0  # V: the direct rule keeps the correction while scale*a is this close to it
    change_weight: float = 0.0  # training reward charge per unit |change of c| / scale
    basis: tuple[float, float, float] | None = None  # 1/s: poles of the controller c blends toward
    tv_weight: float = 0.0  # training reward charge per unit total variation of U over the hold / u_max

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
        if not (np.isfinite(self.tv_weight) and self.tv_weight >= 0):
            raise ValueError(f"residual tv_weight = {self.tv_weight!r} is not allowed; it must be a "
                             "number >= 0")
        if self.basis is not None and not (len(self.basis) == 3 and all(
                isinstance(v, (int, float)) and np.isfinite(v) and v < 0 for v in self.basis)):
            raise ValueError(f"residual basis = {self.basis!r} is not allowed; it must be three negative "
                             "real poles [1/s] (or one, used three times)")

    @classmethod
    def from_config(cls, residual: dict | None) -> ResidualRule:
        """The rule of a ``residual`` hyperparameter mapping (keys ``KEYS``; ``nominal`` is the
        controller's knowledge and is not part of the rule)."""
        residual = dict(residual or {})
        unknown = sorted(set(residual) - set(KEYS))
        if unknown:
            raise ValueError(f"residual settings {unknown} are not allowed; valid keys are {list(KEYS)}")
        rate, basis = residual.get("rate"), residual.get("basis")
        if isinstance(basis, (int, float)):  # one pole: the triple pole
            basis = [basis]
        if isinstance(basis, (list, tuple)):
            basis = tuple(basis) * 3 if len(basis) == 1 else tuple(basis)
        return cls(scale=float(residual.get("scale", 2.0)), rate=None if rate is None else float(rate),
                   deadband=float(residual.get("deadband", 0.0)), band=float(residual.get("band", 0.0)),
                   change_weight=float(residual.get("change_weight", 0.0)), basis=basis,
                   tv_weight=float(residual.get("tv_weight", 0.0)))

    @property
    def n_extra(self) -> int:
        """Entries the rule adds to the plant's observation."""
        return 1 + (self.basis is not None) + self.holds_state

    @property
    def holds_state(self) -> bool:
        """Whether c / scale is part of the observation (it is the agent's state)."""
        return self.rate is not None or bool(self.band) or self.basis is not None

    def next_correction(self, c: Any, a: Any, period: float) -> Any:
        """The correction [V] held for the next control period, from the held one ``c`` and the
        action ``a`` (clipped to [-1, 1]); any batch shape."""
        a = np.clip(a, -1.0, 1.0)
        low = self.low
        if self.rate is None:
            target = self.scale * a if self.basis is None else self.scale * (a + 1.0) / 2.0
            return target if not self.band else np.where(np.abs(target - c) > self.band, target, c)
        push = np.maximum(np.abs(a) - self.deadband, 0.0) / (1.0 - self.deadband)
        return np.clip(c + np.sign(a) * push * self.rate * period, low, self.scale)

    @property
    def low(self) -> float:
        """The correction's lower bound: -scale, or 0 with a basis (a weight between the two
        controllers, never past the nominal one away from the basis)."""
        return 0.0 if self.basis is not None else -self.scale

    def change_charge(self, c_old: Any, c_new: Any) -> Any:
        """What moving the correction from ``c_old`` to ``c_new`` costs in training reward."""
        return self.change_weight * np.abs(np.asarray(c_new) - c_old) / self.scale

    def tv_charge(self, tv: Any, u_max: float) -> Any:
        """What a total variation ``tv`` [V] of U over one hold costs in training reward."""
        return self.tv_weight * np.asarray(tv) / u_max

    def observation_space(self, inner: spaces.Box) -> spaces.Box:
        """The plant's observation space with the rule's entries (in [-1, 1]) appended."""
        k = self.n_extra
        return spaces.Box(np.append(inner.low, -np.ones(k)).astype(np.float32),
                          np.append(inner.high, np.ones(k)).astype(np.float32), dtype=np.float32)

    def extra_obs(self, u_nom: Any, c: Any, u_max: float, du: Any = 0.0) -> list:
        """The entries appended to the observation: U_nominal / u_max (with a basis,
        (U_basis - U_nominal) / u_max; with a rate, band or basis, c / scale)."""
        extra = [np.asarray(u_nom, dtype=float) / u_max]
        if self.basis is not None:
            extra.append(np.broadcast_to(np.asarray(du, dtype=float), np.shape(u_nom)) / u_max)
        if self.holds_state:
            extra.append(np.asarray(c, dtype=float) / self.scale)
        return extra

    def voltage(self, u_nom: Any, c: Any, du: Any = 0.0) -> Any:
        """U before the clip to +-u_max: U_nominal + c, or with a basis U_nominal + (c / scale) * du,
        du = U_basis - U_nominal; any batch shape."""
        if self.basis is None:
            return np.asarray(u_nom) + c
        return np.asarray(u_nom) + np.asarray(c) / self.scale * du


def nominal_voltage(u: Any, u_max: float) -> Any:
    """The nominal controller's voltage as the agent sees and adds to it: clipped to +-u_max, NaN
    (only at a non-finite terminal state) read as 0."""
    return np.clip(np.nan_to_num(np.asarray(u, dtype=float)), -u_max, u_max)


def nominal_controller(plant: str, nominal: dict | None) -> Any:
    """The ``nominal`` flatness controller the residual agent corrects (thesis chapter 5)."""
    from baselines import FlatnessController
    from pma_gym.params import PMAParams

    return FlatnessController(plant=plant, knowledge="nominal", params=PMAParams(**(nominal or {})))


class NominalVoltages:
    """The voltages the correction applies to, from one observation: U_nominal and du =
    U_basis - U_nominal (0 without a basis), each clipped as ``nominal_voltage``."""

    def __init__(self, controller: Any, rule: ResidualRule) -> None:
        from baselines import FlatnessController

        self.controller, self.u_max = controller, float(controller.u_max)
        self.basis = None if rule.basis is None else FlatnessController(
            plant=controller.plant, knowledge="nominal", params=controller.params, poles=rule.basis)

    def reset(self, env: Any = None) -> None:
        for ctrl in (self.controller, self.basis):
            if ctrl is not None:
                ctrl.reset(env)
        self.u_max = float(self.controller.u_max)

    def act(self, obs: Any, info: dict) -> tuple[float, float]:
        u = float(nominal_voltage(self.controller.act(obs, info)[0], self.u_max))
        if self.basis is None:
            return u, 0.0
        return u, float(nominal_voltage(self.basis.act(obs, info)[0], self.u_max)) - u

    def act_batch(self, obs: Any, info: dict) -> tuple[np.ndarray, Any]:
        u = nominal_voltage(self.controller.act_batch(obs, info).reshape(-1), self.u_max)
        if self.basis is None:
            return u, 0.0
        return u, nominal_voltage(self.basis.act_batch(obs, info).reshape(-1), self.u_max) - u


class ResidualStep:
    """The residual agent's step over N plants, batch-first (one plant is N = 1): the held
    correction, the voltages it gives and the charges of the training reward. The training
    wrapper, the batched residual env and the saved agent's policy all step through it.

    One agent step is ``act(a)`` (the correction for the next ``hold`` plant steps), then at each
    plant step ``voltage(u_nom, du)`` (the voltage applied, from that step's nominal voltages) and
    finally ``reward(mean)``. ``end(rows)``: those plants' episodes ended (at a reset, or inside
    the hold of a batch): no correction, and until the next ``act`` their voltages count in no
    charge, so that the next episode's first voltage is free of the total-variation charge.
    """

    def __init__(self, rule: ResidualRule, n: int, u_max: float, hold: int, dt: float) -> None:
        self.rule, self.u_max, self.hold = rule, float(u_max), int(hold)
        self.period = self.hold * float(dt)
        self.c = np.zeros(n)  # the held correction [V]
        # the last U applied (NaN at an episode's start), float32 as applied: the total variation
        # sums float32 differences, as the batched env's training has always done
        self.u_last = np.full(n, np.nan, dtype=np.float32)
        self.charge = np.zeros(n)  # the change charge of the current agent step
        self.tv = np.zeros(n)  # the total variation of U [V] over the current agent step
        self.live = np.zeros(n, dtype=bool)  # in the episode the current agent step started in

    def end(self, rows: Any = slice(None)) -> None:
        """The episodes of plants ``rows`` (an index or mask) ended; the next one starts afresh."""
        self.c[rows] = 0.0
        self.u_last[rows] = np.nan
        self.live[rows] = False

    def observe(self, obs: np.ndarray, u_nom: Any, du: Any, rows: Any = slice(None)) -> np.ndarray:
        """The agent's observations (N, n_obs + n_extra) of plants ``rows``: the plant's with the
        rule's entries at the held correction appended."""
        extra = self.rule.extra_obs(u_nom, self.c[rows], self.u_max, du)
        return np.column_stack([obs, *extra]).astype(np.float32)

    def act(self, a: Any) -> None:
        """The correction for the next agent step from the actions ``a`` (N values in [-1, 1])."""
        c = self.rule.next_correction(self.c, np.asarray(a, dtype=float).reshape(self.c.shape), self.period)
        self.charge = self.rule.change_charge(self.c, c)
        self.c = c
        self.tv = np.zeros_like(self.c)
        self.live[:] = True

    def voltage(self, u_nom: Any, du: Any = 0.0) -> np.ndarray:
        """The voltages (N,) applied at one plant step (float32, as the env's action space holds
        them), counted into the step's total variation."""
        u = np.clip(self.rule.voltage(u_nom, self.c, du), -self.u_max, self.u_max).astype(np.float32)
        step_tv = np.abs(u - self.u_last)
        self.tv += np.where(self.live & ~np.isnan(step_tv), step_tv, 0.0)
        self.u_last = np.where(self.live, u, np.float32(np.nan))
        return u

    def reward(self, mean_reward: Any) -> np.ndarray:
        """The training reward of the agent step: the mean plant reward over the hold, less the
        change and total-variation charges."""
        return mean_reward - self.charge - self.rule.tv_charge(self.tv, self.u_max)
