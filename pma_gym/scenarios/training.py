"""Training and evaluation scenario sets for the agents.

``RandomScenario`` draws domain-randomised training episodes (never the thesis scenarios).
``HoldableRandomScenario`` adds one rule to it: the supply pressure, at t = 0 and after every
random ps step, stays ``margin`` times above the pressure that holds the hardest point of the
episode's reference with its heaviest mass (thesis 4.48), so every episode can be tracked.
``FixedScenarioSet`` cycles through a fixed list of scenarios drawn once with a fixed seed: the
held-out set the evaluation callback keeps the best model on.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pma_gym.model.plant import Plant
from pma_gym.params import ATM, PMAParams
from pma_gym.plants import PLANTS, plant_kind
from pma_gym.references import check_sine_ranges, random_smooth
from pma_gym.scenarios.core import ParamStep, Scenario, ScenarioSampler, check_initial_length
from pma_gym.validation import is_number

#: output range used by random references: metres (length) or radians (joint)
REFERENCE_RANGE = {"length": (0.056, 0.072), "joint": (0.8, 1.3)}


@dataclass(frozen=True)
class RandomScenario(ScenarioSampler):
    """Domain-randomised episodes for training: a random smooth reference, a random
    mass, random friction thresholds, and 0..``max_steps`` random steps of mass, ps and T at
    random times. Ranges are (low, high) tuples; ``sine_amplitude`` (fractions of the reference
    range, at most 0.5) and ``sine_frequency`` (Hz) are the ranges of the reference's sinusoid."""

    plant: str = "joint"
    name: str = "random"
    duration: float = 9.0
    mass: tuple[float, float] | None = None  # default per plant
    ps: tuple[float, float] = (2.5 * ATM, 5.0 * ATM)
    T: tuple[float, float] = (288.0, 318.0)
    zdot_thr: tuple[float, float] = (1e-5, 1e-3)  # log-uniform
    F_thr: tuple[float, float] = (0.1, 1.0)
    max_steps: int = 3
    reference_range: tuple[float, float] | None = None
    sine_amplitude: tuple[float, float] = (0.0, 0.15)
    sine_frequency: tuple[float, float] = (0.25, 1.0)

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ValueError(f"RandomScenario.plant = {self.plant!r}; valid plants are {list(PLANTS)}")
        if not (is_number(self.duration) and np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"RandomScenario.duration = {self.duration!r} s must be positive and finite")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, (int, np.integer)) \
                or self.max_steps < 0:
            raise ValueError(f"RandomScenario.max_steps = {self.max_steps!r} must be an integer >= 0")
        for name in ("mass", "ps", "T", "zdot_thr", "F_thr", "reference_range"):
            rng = getattr(self, name)
            if rng is None:
                continue
            try:
                ok = len(rng) == 2 and all(is_number(v) and np.isfinite(v) for v in rng) and rng[0] <= rng[1]
            except TypeError:
                ok = False
            if not ok:
                raise ValueError(
                    f"RandomScenario.{name} = {rng!r} must be a (low, high) pair of finite numbers, "
                    "low <= high"
                )
        # the ends of every range must be valid parameter values (PMAParams says which)
        for name, field_name in (("mass", "ms"), ("ps", "ps"), ("T", "T"), ("zdot_thr", "zdot_thr"),
                                 ("F_thr", "F_thr")):
            rng = getattr(self, name)
            for v in rng or ():
                try:
                    PMAParams().with_changes(**{field_name: v})
                except ValueError as exc:
                    raise ValueError(f"RandomScenario.{name} = {rng!r}: {exc}") from None
        if self.zdot_thr[0] <= 0:
            raise ValueError(
                f"RandomScenario.zdot_thr = {self.zdot_thr!r} must be positive (it is drawn log-uniformly)"
            )
        check_sine_ranges(self.sine_amplitude, self.sine_frequency, "RandomScenario: ")
        if self.reference_range is not None:
            what = f"RandomScenario.reference_range = {self.reference_range!r}:"
            kind = plant_kind(self.plant)
            for y in self.reference_range:
                if kind.straightens and not y > 0:
                    raise ValueError(f"{what} joint angles must be positive (alpha = 0: straight joint)")
                z = y if kind.output_is_length else float(kind.to_length(y, PMAParams()))
                check_initial_length(z, self.plant, PMAParams(), f"{what} the length at {y!r}")

    def sample(self, rng: np.random.Generator) -> Scenario:
        mass = self.mass or plant_kind(self.plant).train_mass
        lo, hi = self.reference_range or REFERENCE_RANGE[self.plant]
        ref = random_smooth(rng, lo, hi, self.duration, sine_amplitude=self.sine_amplitude,
                            sine_frequency=self.sine_frequency)
        log_thr = np.log(self.zdot_thr)
        params = {
            "ms": float(rng.uniform(*mass)),
            "zdot_thr": float(np.exp(rng.uniform(*log_thr))),
            "F_thr": float(rng.uniform(*self.F_thr)),
        }
        n = int(rng.integers(0, self.max_steps + 1))
        times = np.sort(rng.uniform(0.5, self.duration, size=n))
        schedule = []
        for t in times:
            which = str(rng.choice(["ms", "ps", "T"]))
            value = float(rng.uniform(*{"ms": mass, "ps": self.ps, "T": self.T}[which]))
            schedule.append(ParamStep(float(t), {which: value}))
        y0 = float(ref(0.0)[0])
        z0 = float(plant_kind(self.plant).to_length(y0, PMAParams()))
        return Scenario(
            name=self.name, plant=self.plant, reference=ref, duration=self.duration,
            params=params, schedule=tuple(schedule), z_init=z0,
        )


def holding_pressure(plant: str, y: Any, ms: float) -> float:
    """Largest equilibrium pressure (thesis 4.48) over outputs ``y`` with mass ``ms``, Pa."""
    par = PMAParams(ms=ms)
    y = np.asarray(y, dtype=float)
    kind = plant_kind(plant)
    z = kind.to_length(y, par)
    pl = Plant(load=kind.load)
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
