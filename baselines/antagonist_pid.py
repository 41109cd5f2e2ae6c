"""A classical MIMO baseline for the antagonistic joint: PID on the angle, mean-pressure loop, and
an inner pressure loop per valve (docs/model.md 11.9).

The cascade industrial antagonistic axes use, with the angle and the mean pressure of the pair as
the controlled outputs:

    dp    = kp e + ki int(e) + kd (theta_d' - omega),   e = theta_d - theta     (pressure difference)
    p_m   = sigma_d / 2 + km int(sigma_d / 2 - (p1 + p2) / 2)                    (mean pressure)
    p1_d  = p_m + dp / 2,  p2_d = p_m - dp / 2      (each clipped to [p0, ps])
    u_i   = clip(kv (p_i_d - p_i), -u_max, u_max)                               (inner loop per valve)

No model enters but the nominal p0 and ps for the clip. The angle integral starts where the command
equals the measured pressure difference (a bumpless start on the reference) and stops while the
command is clipped (anti-windup). Gains may be arrays of the batch shape, so one batch can hold
plants under different gains (the tuning search does). Each instance keeps its integrators:
use a new one (or ``reset()``) for every run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pma_gym.params import PMAParams
from pma_gym.validation import check_positive

#: gains of the search in ``benchmarks/antagonist_pid_tune.py`` (docs/model.md 11.9)
TUNED = {"kp": 1.8e7, "ki": 5.76e9, "kd": 7.2e5, "km": 5.0, "kv": 1.0e-3}


@dataclass
class AntagonistPID:
    """PID angle loop (Pa of pressure difference per rad), mean-pressure integral loop (1/s) and
    proportional pressure loops (V/Pa), sampled every ``dt`` s; the model-loop runner's controller
    signature ``(state, theta_dd, theta_ref, y2_ref, params, joint) -> (u1, u2)`` with y2 the
    pressure sum."""

    kp: Any = TUNED["kp"]
    ki: Any = TUNED["ki"]
    kd: Any = TUNED["kd"]
    km: Any = TUNED["km"]
    kv: Any = TUNED["kv"]
    params: PMAParams = PMAParams()
    dt: float = 1e-3
    u_max: float = 5.0
    _state: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kv"):
            value = np.asarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value) & (value > 0)):
                raise ValueError(f"{name} = {getattr(self, name)!r} must be finite and > 0")
        for name in ("kd", "km"):
            value = np.asarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value) & (value >= 0)):
                raise ValueError(f"{name} = {getattr(self, name)!r} must be finite and >= 0")
        check_positive("dt", self.dt)
        check_positive("u_max", self.u_max)

    def reset(self) -> None:
        """Forget the integrators: the next call starts bumpless again."""
        self._state.clear()

    def __call__(self, state: tuple, theta_dd: Any, theta_ref: tuple, y2_ref: tuple,
                 params: PMAParams | None = None, joint: Any = None) -> tuple[Any, Any]:
        """Voltages (u1, u2) for ``state = (theta, omega, p1, p2)``; ``theta_dd``, ``params`` and
        ``joint`` (the plant's) are not used: this controller knows no model."""
        theta, omega, p1, p2 = state
        e, ed = theta_ref[0] - theta, theta_ref[1] - omega
        mean_err = y2_ref[0] / 2 - (p1 + p2) / 2
        s = self._state
        if not s:  # bumpless: the integral that gives the measured pressure difference now
            s["i"] = (p1 - p2 - self.kp * e - self.kd * ed) / self.ki
            s["im"] = np.zeros(np.shape(mean_err))
        raw = self.kp * e + self.ki * s["i"] + self.kd * ed
        span = self.params.ps - self.params.p0
        dp = np.clip(raw, -span, span)
        # anti-windup: integrate unless clipped and the error would push further out
        s["i"] = s["i"] + np.where((raw == dp) | (np.sign(e) != np.sign(raw)), e, 0.0) * self.dt
        s["im"] = s["im"] + mean_err * self.dt
        p_m = y2_ref[0] / 2 + self.km * s["im"]
        lo, hi = self.params.p0, self.params.ps
        p1_d, p2_d = np.clip(p_m + dp / 2, lo, hi), np.clip(p_m - dp / 2, lo, hi)
        return (np.clip(self.kv * (p1_d - p1), -self.u_max, self.u_max),
                np.clip(self.kv * (p2_d - p2), -self.u_max, self.u_max))
