"""Training and evaluation scenario sets for the agents (issue 4).

Training episodes are domain-randomised (``pma_gym.scenarios.RandomScenario``), never the thesis
scenarios. ``HoldableRandomScenario`` adds one rule to it: the supply pressure, at t = 0 and after
every random ps step, stays ``margin`` times above the pressure that holds the hardest point of
the episode's reference with its heaviest mass (thesis 4.48), so every episode can be tracked.
``FixedScenarioSet`` cycles through a fixed list of scenarios drawn once with a fixed seed: the
held-out set the evaluation callback keeps the best model on.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pma_gym.model.load import joint_length
from pma_gym.model.plant import Plant
from pma_gym.params import ATM, PMAParams
from pma_gym.scenarios import ParamStep, RandomScenario, Scenario, ScenarioSampler


def holding_pressure(plant: str, y: Any, ms: float) -> float:
    """Largest equilibrium pressure (thesis 4.48) over outputs ``y`` with mass ``ms``, Pa."""
    par = PMAParams(ms=ms)
    y = np.asarray(y, dtype=float)
    z = y if plant == "length" else joint_length(y, par)
    pl = Plant(load="vertical" if plant == "length" else "joint")
    return float(np.max(pl.equilibrium_pressure(z, par)))


@dataclass(frozen=True)
class HoldableRandomScenario(RandomScenario):
    """``RandomScenario`` whose supply pressure always suffices to hold the reference.

    Args (beyond ``RandomScenario``'s):
        margin: ps >= margin * (largest holding pressure of the reference at the heaviest mass).
        ps_initial: supply pressure at t = 0 before the margin rule, Pa (3 atm, Table 4.1).
    """

    margin: float = 1.15
    ps_initial: float = 3 * ATM

    def sample(self, rng: np.random.Generator) -> Scenario:
        sc = super().sample(rng)
        lo, hi = sc.reference.bounds()
        masses = [sc.params["ms"]] + [s.changes["ms"] for s in sc.schedule if "ms" in s.changes]
        need = self.margin * holding_pressure(self.plant, np.linspace(lo, hi, 9), max(masses))
        schedule = tuple(
            ParamStep(s.t, {"ps": max(s.changes["ps"], need)}) if "ps" in s.changes else s
            for s in sc.schedule
        )
        params = {**sc.params, "ps": max(self.ps_initial, need)}
        return replace(sc, params=params, schedule=schedule)


class FixedScenarioSet(ScenarioSampler):
    """Returns ``scenarios[0], scenarios[1], ...`` in turn at each reset (a fixed evaluation set)."""

    def __init__(self, scenarios: list[Scenario], name: str = "fixed-set") -> None:
        if not scenarios:
            raise ValueError("FixedScenarioSet needs at least one scenario, got an empty list")
        plants = {s.plant for s in scenarios}
        if len(plants) != 1:
            raise ValueError(f"FixedScenarioSet scenarios mix plants {sorted(plants)}; use one plant")
        self.scenarios = list(scenarios)
        self.plant = plants.pop()
        self.name = name
        self._i = 0

    def sample(self, rng: np.random.Generator) -> Scenario:
        sc = self.scenarios[self._i % len(self.scenarios)]
        self._i += 1
        return sc


def make_sampler(plant: str, kwargs: dict | None = None) -> HoldableRandomScenario:
    """The training sampler for ``plant`` with ``kwargs`` overriding its ranges (YAML ``scenario:``)."""
    kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in (kwargs or {}).items()}
    return HoldableRandomScenario(plant=plant, **kw)


def eval_scenarios(sampler: ScenarioSampler, n: int, seed: int, name: str = "eval") -> list[Scenario]:
    """``n`` scenarios drawn once from ``sampler`` with a generator seeded by ``seed``, renamed."""
    rng = np.random.default_rng(seed)
    return [replace(sampler.sample(rng), name=f"{name}-{i}") for i in range(n)]
