"""Held-out benchmark scenarios: episodes the agents never trained on.

* ``sticky-steps``: small set-point steps (0.01-0.03 rad) that the Karnopp friction makes sticky
  (high force threshold F_thr 0.8-1.0 N), constant mass.
* ``mismatch-mass-heavy`` / ``mismatch-mass-light``: the true mass is 20-30 % above / below the
  nominal 0.75 kg the ``nominal`` controllers are designed for, with no parameter step, on the
  thesis joint sinusoid.
* ``mismatch-ps-high`` / ``mismatch-ps-low``: the true supply pressure is 20-30 % above / 20 %
  below the nominal 3 atm, no step, on a sinusoid around 1.2 rad (which the low supply can hold).

Each is a ``ScenarioSampler`` drawing its magnitudes from the seed, so seeds matter; the thesis
scenarios are deterministic. ``NOMINAL`` gives the parameters a ``nominal`` controller believes
for a scenario (``nominal_params``): the held-out set's design values, else the scenario's
initial values (the controller is then blind only to the steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pma_gym.model.load import joint_length
from pma_gym.params import ATM, PMAParams
from pma_gym.references import Constant, Sinusoid, SmoothStep, Sum
from pma_gym.scenarios.core import Scenario, ScenarioSampler

#: nominal joint parameters: the thesis joint mass, Table 4.1 otherwise
JOINT_NOMINAL: dict[str, float] = {"ms": 0.75}


@dataclass(frozen=True)
class StickySteps(ScenarioSampler):
    """Small smooth set-point steps every 1.5 s around 1.0 rad with sticky Karnopp friction."""

    plant: str = "joint"
    name: str = "sticky-steps"
    duration: float = 9.0

    def sample(self, rng: np.random.Generator) -> Scenario:
        level = 1.0
        parts = [Constant(level)]
        for t0 in (1.5, 3.0, 4.5, 6.0, 7.5):
            d = float(rng.uniform(0.01, 0.03)) * float(rng.choice([-1.0, 1.0]))
            parts.append(SmoothStep(0.0, d, t0=t0, duration=0.3))
        params = {**JOINT_NOMINAL, "F_thr": float(rng.uniform(0.8, 1.0))}
        z0 = float(joint_length(level, PMAParams(**params)))
        return Scenario(self.name, "joint", Sum(tuple(parts)), self.duration, params, (), z0, "karnopp",
                        "small sticky set-point steps (held-out)")


@dataclass(frozen=True)
class Mismatch(ScenarioSampler):
    """The true ``param`` is ``nominal * (1 + sign * U(lo, hi))``, no step, on a sinusoid."""

    plant: str = "joint"
    name: str = "mismatch"
    param: str = "ms"
    sign: float = 1.0
    lo: float = 0.2
    hi: float = 0.3
    centre: float = 1.1
    amplitude: float = 0.2
    duration: float = 9.0

    def sample(self, rng: np.random.Generator) -> Scenario:
        nominal = PMAParams(**JOINT_NOMINAL)
        value = getattr(nominal, self.param) * (1.0 + self.sign * float(rng.uniform(self.lo, self.hi)))
        params = {**JOINT_NOMINAL, self.param: float(value)}
        ref = Sinusoid(self.centre, self.amplitude, math.pi)
        z0 = float(joint_length(self.centre, PMAParams(**params)))
        desc = f"true {self.param}"
        return Scenario(self.name, "joint", ref, self.duration, params, (), z0, "karnopp", desc +
                        f" {self.sign * self.lo:+.0%}..{self.sign * self.hi:+.0%} off nominal")


HELD_OUT: dict[str, ScenarioSampler] = {
    s.name: s
    for s in (
        StickySteps(),
        Mismatch(name="mismatch-mass-heavy", param="ms", sign=1.0),
        Mismatch(name="mismatch-mass-light", param="ms", sign=-1.0),
        Mismatch(name="mismatch-ps-high", param="ps", sign=1.0, centre=1.2, amplitude=0.15),
        Mismatch(name="mismatch-ps-low", param="ps", sign=-1.0, lo=0.2, hi=0.2, centre=1.2, amplitude=0.15),
    )
}

#: scenario name -> parameters a ``nominal`` controller believes (overrides of Table 4.1)
NOMINAL: dict[str, dict[str, float]] = {name: dict(JOINT_NOMINAL) for name in HELD_OUT}

#: parameters the flatness / PID controllers use (friction thresholds are not among them)
_MODEL_NAMES = ("ms", "ps", "T", "C", "K")


def nominal_params(scenario: Scenario, base: PMAParams | None = None) -> PMAParams:
    """What a ``nominal`` controller believes in ``scenario``: ``NOMINAL`` or the initial values.

    ``base`` (default Table 4.1) is what it knows of the plant otherwise, e.g. the parameters
    fitted by ``pma-gym identify`` (``pma-gym benchmark --params``).
    """
    base = base or PMAParams()
    if scenario.name in NOMINAL:
        return base.with_changes(**NOMINAL[scenario.name])
    init = scenario.initial_params(base)
    return base.with_changes(**{k: getattr(init, k) for k in _MODEL_NAMES})


__all__ = ["ATM", "HELD_OUT", "JOINT_NOMINAL", "NOMINAL", "Mismatch", "StickySteps", "nominal_params"]
