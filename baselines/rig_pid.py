"""The PID made ready for a rig: the cascade of ``baselines.pid`` on the rig-ready flatness
controller's state estimate and valve inversion (``baselines.rig``).

On the realistic rig the PID fed by the extended-state observer leaves the range on every thesis
joint scenario: its derivative reads the observer's noisy, lagging rate, and nothing in it knows
of the 5 ms of delay in the loop. ``RigPID`` keeps the PID's law, the outer PID on the length
error commanding a pressure (feed-forward the equilibrium pressure) and the inner P loop on the
pressure, and takes from ``RigFlatnessController`` what the rig needs:

* the state (p, z, z') from the EKF on the delayed readings, predicted over the sensing delay
  and the valve's dead time to when the command of now first reaches the spool;
* the valve's lag and deadband inverted (the cascade's voltage is the effective voltage wanted);
* the stick hold on a resting set point.

The cascade's voltage takes the flatness law's place in that controller (``_law``), so every
rule is the one of ``baselines.rig``. The integrator steps once per control step, on the error
of the predicted state, with the PID's conditional anti-windup. With the ideal rig the
estimate is the exact state, the inversions are identities and the hold is off: the voltage is
``PID``'s, bit for bit (``tests/test_rig_robustness.py``).

Gains: ``RIG_GAINS``, tuned with ``pma-gym sweep --kind baseline --baseline rig-pid`` on the
realistic rig (``results/README.md`` names the sweep's folder).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.pid import NOMINAL, cascade_voltage, feedforward_pressure, integrate
from baselines.rig import RigFlatnessController
from pma_gym.params import PMAParams

#: (Kp [Pa/m], Ki [Pa/(m s)], Kd [Pa s/m], Kp_p [V/Pa]) on the realistic rig: the baseline sweep's best
#: (``results/sweeps/rig-pid-1ms-tuned/best.yml``), factors 1.06, 2.69, 1.20, 1.05 on the PID's
#: ``DEFAULT_GAINS["joint"]``, which the sweep started from
RIG_GAINS: tuple[float, float, float, float] = (53076803.863598265, 673470754.8213527, 1201945.0985893183,
                                                0.00010519726230559965)


class RigPID(RigFlatnessController):
    """Cascaded PID through the rig's delays and valve (module docstring).

    Args:
        plant: ``"length"`` or ``"joint"``; ``reset(env)`` takes the env's kind.
        gains: ``(Kp, Ki, Kd, Kp_p)``, each finite and >= 0 (default ``RIG_GAINS``).
        params: the nominal parameters of the feed-forward and of the observer's and predictor's
            model (default ``baselines.pid.NOMINAL[plant]``, the PID's tuning point).
        u_max: output saturation, V; ``reset(env)`` takes the env's.
        hold: the stick hold, in encoder steps (0: off), as ``RigFlatnessController``'s.
    """

    def __init__(self, plant: str = "joint", gains: Sequence[float] | None = None,
                 params: PMAParams | None = None, u_max: float = 5.0, hold: float = 1.0) -> None:
        super().__init__(plant=plant, knowledge="nominal", params=params or NOMINAL.get(plant), u_max=u_max,
                         hold=hold)
        if gains is not None and (len(gains) != 4 or not all(np.isfinite(g) and g >= 0 for g in gains)):
            raise ValueError(f"gains = {gains!r} must be four finite numbers >= 0 (Kp, Ki, Kd, Kp_p)")
        self.pid_gains = tuple(float(g) for g in (gains if gains is not None else RIG_GAINS))
        self._integral, self._e = 0.0, None

    def reset(self, env: Any) -> None:
        super().reset(env)
        self._integral = 0.0

    def voltage(self, info: dict) -> float:
        """The command of this step, V; steps the integrator on the error the cascade saw first."""
        self._e = None
        u = super().voltage(info)
        if self._e is not None and np.isfinite(self._e).all():
            e, u_raw = self._e
            self._integral = integrate(self._integral, e, min(max(u_raw, -self.u_max), self.u_max), u_raw,
                                       self._model.dt)
        return u

    def _law(self, x: tuple, zdd: Any, ref: Sequence[float], par: PMAParams) -> float:
        """The cascade's voltage at the (predicted) state x, clipped to u_max, V."""
        p, z, zdot = x
        e, edot = z - ref[0], zdot - ref[1]
        p_ff = feedforward_pressure(self.plant, ref[0], par, self._model.law)
        u_raw = float(np.squeeze(cascade_voltage(self.pid_gains, e, edot, self._integral, p, p_ff)))
        if self._e is None:  # the step's own error (the lag inversion asks again one step on)
            self._e = (float(np.squeeze(e)), u_raw)
        return min(max(u_raw, -self.u_max), self.u_max)
