"""Scenarios: which episode an env runs (docs/model.md section 3).

* ``core``: ``Scenario`` (one fully specified episode), ``ParamStep``, ``ScenarioSampler``;
* ``thesis``: the thesis catalogue ``THESIS_SCENARIOS``;
* ``training``: the domain-randomised training samplers and fixed evaluation sets of the agents;
* ``benchmark``: the held-out benchmark set ``HELD_OUT`` and what a nominal controller believes.

``SCENARIOS`` holds the names an env accepts; ``get_scenario`` resolves a name, object or sampler.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pma_gym.plants import PLANTS
from pma_gym.references import Constant
from pma_gym.scenarios.benchmark import (
    HELD_OUT,
    JOINT_NOMINAL,
    NOMINAL,
    Mismatch,
    StickySteps,
    nominal_params,
)
from pma_gym.scenarios.core import SCHEDULABLE, ParamStep, Scenario, ScenarioSampler, check_initial_length
from pma_gym.scenarios.physical import PHYSICAL_SCENARIOS
from pma_gym.scenarios.thesis import JOINT_SINE, LENGTH_SINE, THESIS_SCENARIOS, Z_SET
from pma_gym.scenarios.training import (
    REFERENCE_RANGE,
    FixedScenarioSet,
    HoldableRandomScenario,
    RandomScenario,
    eval_scenarios,
    holding_pressure,
    make_sampler,
)
from pma_gym.validation import resolve

SCENARIOS: dict[str, Scenario | Callable[[str], ScenarioSampler]] = {
    **THESIS_SCENARIOS,
    **PHYSICAL_SCENARIOS,
    "random": lambda plant: RandomScenario(plant=plant),
}

DEFAULT_SCENARIO = {"length": "thesis-2", "joint": "thesis-6"}
#: the default scenario of each plant kind under each force law
DEFAULT_SCENARIOS = {
    "thesis": DEFAULT_SCENARIO, "physical": {"length": "physical-length", "joint": "physical-joint"},
}


def catalogue(plant: str) -> dict[str, Scenario]:
    """The named scenarios (thesis and physical) of the plant kind ``plant``."""
    return {k: s for k, s in {**THESIS_SCENARIOS, **PHYSICAL_SCENARIOS}.items() if s.plant == plant}


def evaluation_set(sampler: ScenarioSampler, n: int, seed: int) -> FixedScenarioSet:
    """``n`` scenarios drawn once from ``sampler`` (``eval_scenarios``), run in turn at each reset."""
    return FixedScenarioSet(eval_scenarios(sampler, n, seed))


def get_scenario(scenario: Any, plant: str) -> Scenario | ScenarioSampler:
    """Resolve a scenario name, ``Scenario`` or ``ScenarioSampler`` for the given plant kind."""
    scenario = resolve(scenario, SCENARIOS, (Scenario, ScenarioSampler),
                       "unknown scenario {value!r}; valid names are {names}", names=list(SCENARIOS),
                       make=lambda entry: entry if isinstance(entry, Scenario) else entry(plant),
                       wrong_type="scenario must be a name, a Scenario or a ScenarioSampler, got {value!r}")
    if scenario.plant != plant:
        raise ValueError(
            f"scenario {scenario.name!r} is for the {scenario.plant!r} plant, not {plant!r}"
        )
    return scenario

__all__ = [
    "DEFAULT_SCENARIO", "DEFAULT_SCENARIOS", "HELD_OUT", "PHYSICAL_SCENARIOS",
    "JOINT_NOMINAL", "JOINT_SINE", "LENGTH_SINE", "NOMINAL", "PLANTS",
    "REFERENCE_RANGE", "SCENARIOS", "SCHEDULABLE", "THESIS_SCENARIOS", "Z_SET", "Constant",
    "FixedScenarioSet", "HoldableRandomScenario", "Mismatch", "ParamStep", "RandomScenario", "Scenario",
    "ScenarioSampler", "StickySteps", "catalogue", "check_initial_length", "eval_scenarios",
    "evaluation_set", "get_scenario",
    "holding_pressure", "make_sampler", "nominal_params",
]
