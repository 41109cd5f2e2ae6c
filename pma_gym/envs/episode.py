"""What both envs share around the step rules: validated settings, the start of an episode
(Gymnasium's ``initial``) and the parameter schedule. Plain Python, one plant at a time."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from pma_gym.envs.sensing import Rig
from pma_gym.model.friction import FRICTIONS as FRICTION_LAWS
from pma_gym.model.muscle import ForceLaw, resolve_force_law
from pma_gym.model.plant import Plant
from pma_gym.params import PMAParams
from pma_gym.plants import PlantKind, require
from pma_gym.scenarios import DEFAULT_SCENARIOS, Scenario, ScenarioSampler, check_initial_length, get_scenario
from pma_gym.validation import check_positive

FRICTIONS = tuple(sorted(FRICTION_LAWS))  # the friction registry's names: karnopp, viscous


@dataclass(frozen=True)
class EnvSettings:
    """The env's arguments, checked once; the single and the batched env take the same ones."""

    plant: str | PlantKind = "length"  # a name of ``pma_gym.plants.PLANTS`` or the kind; kept as its name
    friction: str | None = None
    valve: Any = "thesis"
    dt: float = 1e-3
    substeps: int = 1
    u_max: float = 5.0
    params: PMAParams | dict | None = None
    error_weight: float = 1.0
    effort_weight: float = 1e-3
    rate_weight: float = 1e-2
    abs_error_weight: float = 0.0
    termination_penalty: float = 1.0
    integrator: Any = "rk4"
    force_law: Any = "thesis"
    sensors: Any = None
    valve_dynamics: Any = None
    kind: PlantKind = field(init=False)
    law: ForceLaw = field(init=False)
    base_params: PMAParams = field(init=False)
    user_params: tuple[str, ...] = field(init=False)
    #: (scenario, parameter names) already warned about: once per env, not per episode
    warned_overrides: set = field(init=False, default_factory=set, compare=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        kind = self.plant if isinstance(self.plant, PlantKind) else require(self.plant, "one_muscle",
                                                                            "PMAEnv")
        set_(self, "kind", kind)
        set_(self, "plant", self.kind.name)
        set_(self, "law", resolve_force_law(self.force_law))
        set_(self, "dt", check_positive("dt", self.dt))
        set_(self, "substeps", check_positive("substeps", self.substeps, integer=True))
        set_(self, "u_max", check_positive("u_max", self.u_max))
        for name in ("error_weight", "effort_weight", "rate_weight", "abs_error_weight",
                     "termination_penalty"):
            w = getattr(self, name)
            if isinstance(w, bool) or not (isinstance(w, (int, float)) and np.isfinite(w) and w >= 0):
                raise ValueError(f"{name} = {w!r} is not allowed; it must be a finite number >= 0")
            set_(self, name, float(w))
        if self.friction is not None and self.friction not in FRICTIONS:
            raise ValueError(f"unknown friction {self.friction!r}; valid names are {list(FRICTIONS)}")
        params = self.params
        if isinstance(params, dict):
            user = tuple(sorted(params))
            params = PMAParams().with_changes(**params)
        elif params is None or isinstance(params, PMAParams):
            params = params or PMAParams()
            default = PMAParams().as_dict()
            user = tuple(k for k, v in params.as_dict().items() if np.ndim(v) == 0 and v != default[k])
        else:
            raise ValueError(f"params must be a PMAParams or a dict of overrides, got {params!r}")
        arrays = sorted(k for k, v in params.as_dict().items() if np.ndim(v) != 0)
        if arrays:
            raise ValueError(
                f"params {arrays} are arrays; the envs need a number for each (a batch of plants with "
                "different parameters is a list of scenarios, one per env, each with its own params)"
            )
        set_(self, "base_params", params)
        set_(self, "user_params", user)
        Plant(load=self.kind.load, valve=self.valve, integrator=self.integrator)  # checks the names
        self.rig()  # checks the sensors and the valve dynamics

    def rig(self) -> Rig:
        """A new rig (valve dynamics and sensors) for one env: they keep state."""
        return Rig(self.sensors, self.valve_dynamics, self.plant, self.dt)

    @property
    def plant_model(self) -> Plant:
        """The plant's load and force law (for equilibrium pressures)."""
        return Plant(load=self.kind.load, force_law=self.law)

    @property
    def weights(self) -> tuple[float, float, float, float]:
        return self.error_weight, self.effort_weight, self.rate_weight, self.abs_error_weight

    def scenario_source(self, scenario: Any) -> Scenario | ScenarioSampler:
        """A scenario name, object or sampler for this plant kind (``None``: the kind's default
        for the force law)."""
        if scenario is None:
            defaults = DEFAULT_SCENARIOS.get(self.law.name, DEFAULT_SCENARIOS["physical"])
            if self.plant not in defaults:
                raise ValueError(f"the {self.plant!r} plant has no default scenario; pass scenario= (a name "
                                 "or a Scenario for this plant)")
            scenario = defaults[self.plant]
        return get_scenario(scenario, self.plant)


@dataclass
class Episode:
    """One plant's episode as it starts: scenario, parameters at t = 0, state, length in steps."""

    scenario: Scenario
    params: PMAParams
    friction: str
    state: tuple[float, float, float]
    n_steps: int
    schedule: ParamSchedule


def check_episode(settings: EnvSettings, name: str, duration: float, force_law: str,
                  params: Any) -> int:
    """The length in steps of an episode of scenario ``name`` (``duration`` s, made for
    ``force_law``, setting the parameters named in ``params``) under ``settings``; ValueError if
    the env cannot run it. Warns once if the scenario overrides parameters the user gave."""
    overridden = tuple(k for k in settings.user_params if k in params)
    if overridden and (name, overridden) not in settings.warned_overrides:
        settings.warned_overrides.add((name, overridden))
        given = {k: getattr(settings.base_params, k) for k in overridden}
        sets = {k: params[k] for k in overridden}
        gym.logger.warn(
            f"params {given} are overridden by scenario {name!r}, which sets {sets}; to simulate other "
            "values, pass a scenario that does not set them"
        )
    dt = settings.dt
    n_steps = int(round(duration / dt))
    if n_steps < 1:
        raise ValueError(
            f"dt = {dt!r} s is longer than the scenario {name!r} ({duration!r} s); "
            "it must be at most the duration"
        )
    if n_steps > 2**53:  # step counts stay exact integers (and fit the compiled step's int64)
        raise ValueError(
            f"dt = {dt!r} s makes the scenario {name!r} {n_steps:.3g} steps long; it must be at "
            f"least {duration / 2**53:.3g} s"
        )
    if (force_law == "thesis") != (settings.law.name == "thesis"):
        raise ValueError(
            f"scenario {name!r} lies in the working range of the {force_law!r} force law; "
            f"the env uses force_law {settings.law.name!r}: pick a scenario made for it (the default does)"
        )
    return n_steps


def start_episode(settings: EnvSettings, scenario: Scenario, state: Any | None = None) -> Episode:
    """The start of an episode (Gymnasium's ``initial``): at rest at the equilibrium pressure of
    the scenario's initial length, or at ``state`` = (p [Pa], z [m], zdot [m/s]); checked."""
    n_steps = check_episode(settings, scenario.name, scenario.duration, scenario.force_law, scenario.params)
    params = scenario.initial_params(settings.base_params)
    plant, law = settings.plant, settings.law
    if state is None:
        z = scenario.z_init
        check_initial_length(z, plant, params, f"scenario {scenario.name!r} z_init", law)
        state = (float(settings.plant_model.equilibrium_pressure(z, params)), z, 0.0)
    try:
        p, z, zdot = (float(v) for v in state)
    except (TypeError, ValueError):
        raise ValueError(
            f"options['state'] = {state!r} must be three finite numbers (p [Pa], z [m], zdot [m/s])"
        ) from None
    if not (all(np.isfinite((p, z, zdot))) and p > 0):
        raise ValueError(
            f"options['state'] = {state!r} must be three finite numbers (p [Pa], z [m], zdot [m/s]) "
            "with p > 0"
        )
    lo, hi = law.lengths(params)
    hi_all = settings.kind.top_length(hi, params)
    if not (lo < z < hi_all):
        raise ValueError(
            f"options['state'] length z = {z!r} m lies outside the working range "
            f"({float(lo):g}, {float(hi_all):g}) m of the {plant} plant with the {law.name!r} force law"
        )
    schedule = ParamSchedule(scenario)
    params = schedule.apply(params, 0.0)
    friction = settings.friction or scenario.friction or "karnopp"
    return Episode(scenario, params, friction, (p, z, zdot), n_steps, schedule)


class ParamSchedule:
    """A scenario's parameter steps, applied in order as time passes: at a step time the new
    values act from that time on (the info at t shows them; the step that ends at t used the old)."""

    def __init__(self, scenario: Scenario) -> None:
        self._steps = scenario.schedule
        self._next = 0

    @property
    def next_time(self) -> float:
        """Time of the next step not yet applied (inf when none is left)."""
        return self._steps[self._next].t if self._next < len(self._steps) else np.inf

    def due(self, t: float) -> bool:
        """Whether a step is due at or before t (1e-9 s grace for the time grid's rounding)."""
        return self.next_time <= t + 1e-9

    def apply(self, params: PMAParams, t: float) -> PMAParams:
        """``params`` with every step due by t applied."""
        while self.due(t):
            params = params.with_changes(**self._steps[self._next].changes)
            self._next += 1
        return params


def pick_scenario(source: Scenario | ScenarioSampler, rng: np.random.Generator) -> Scenario:
    """The scenario of a new episode: the source itself, or a draw from the env's generator."""
    return source.sample(rng) if isinstance(source, ScenarioSampler) else source
