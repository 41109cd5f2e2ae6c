"""Training and evaluation scenario sets for the agents.

``RandomScenario`` draws domain-randomised training episodes (never the thesis scenarios).
``HoldableRandomScenario`` adds one rule to it: the supply pressure, at t = 0 and after every
random ps step, stays ``margin`` times above the pressure that holds the hardest point of the
episode's reference with its heaviest mass (thesis 4.48), so every episode can be tracked.
``FixedScenarioSet`` cycles through a fixed list of scenarios drawn once with a fixed seed: the
held-out set the evaluation callback keeps the best model on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from pma_gym.model import fast
from pma_gym.model.plant import Plant
from pma_gym.params import ATM, PMAParams
from pma_gym.plants import plant_kind, supporting
from pma_gym.references import SmoothTerms, check_sine_ranges, random_smooth_terms, smooth_draws
from pma_gym.scenarios.core import ParamStep, Scenario, ScenarioSampler, check_initial_length
from pma_gym.validation import is_number

#: Table 4.1, the parameters a drawn reference is mapped to lengths with (made once: it is checked)
_TABLE = PMAParams()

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
        valid = supporting("one_muscle")
        if self.plant not in valid:
            raise ValueError(f"RandomScenario.plant = {self.plant!r}; valid plants are {list(valid)}")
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

    @property
    def mass_range(self) -> tuple[float, float]:
        """The range of ``ms``, kg: ``mass`` or the plant's default."""
        return self.mass or plant_kind(self.plant).train_mass

    def draw(self, rngs: Sequence[np.random.Generator]) -> EpisodeDraws:
        """New episodes as arrays, one row per generator (each row from its own generator, so an
        env's episodes depend on its seed alone). The ranges were checked when the sampler was
        made; nothing is checked per draw.

        Each row: the reference of ``random_smooth`` in ``reference_range``; ``ms`` uniform in the
        mass range, ``zdot_thr`` log-uniform, ``F_thr`` uniform; 0..``max_steps`` parameter steps
        (uniform) at sorted times uniform in [0.5, duration], each of ``ms``, ``ps`` or ``T``
        (one third each) to a value uniform in that parameter's range."""
        n_ref, n_steps = smooth_draws(), self.max_steps
        u = np.empty((len(rngs), n_ref + 4 + 3 * n_steps))
        for row, rng in zip(u, rngs, strict=True):
            rng.random(out=row)
        lo, hi = self.reference_range or REFERENCE_RANGE[self.plant]
        ref = random_smooth_terms(u[:, :n_ref], lo, hi, self.duration, None, self.sine_amplitude,
                                  self.sine_frequency)
        u = u[:, n_ref:]
        names, low, span = self._step_ranges
        params = {
            "ms": _uniform(self.mass_range, u[:, 0]),
            "zdot_thr": np.exp(_uniform(self._log_zdot_thr, u[:, 1])),
            "F_thr": _uniform(self.F_thr, u[:, 2]),
        }
        count = np.floor((n_steps + 1) * u[:, 3])
        t = _uniform((0.5, self.duration), u[:, 4:4 + n_steps])
        t = np.sort(np.where(np.arange(n_steps) < count[:, None], t, np.inf), axis=1)
        which = np.floor(len(names) * u[:, 4 + n_steps:4 + 2 * n_steps]).astype(np.int64)
        value = low[which] + span[which] * u[:, 4 + 2 * n_steps:]
        z0 = plant_kind(self.plant).to_length(ref.start(), _TABLE)
        return EpisodeDraws(self.name, self.plant, float(self.duration), params, ref, z0, t, names, which,
                            value)

    @cached_property
    def _step_ranges(self) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """The parameters a step may change, their lows and the widths of their ranges."""
        ranges = {"ms": self.mass_range, "ps": self.ps, "T": self.T}
        low = np.array([r[0] for r in ranges.values()])
        return tuple(ranges), low, np.array([r[1] for r in ranges.values()]) - low

    @cached_property
    def _log_zdot_thr(self) -> np.ndarray:
        return np.log(self.zdot_thr)

    def sample(self, rng: np.random.Generator) -> Scenario:
        """One episode as a (validated) ``Scenario``: the first row of ``draw([rng])``."""
        return self.draw([rng]).scenario(0)


def _uniform(bounds: Any, u: np.ndarray) -> np.ndarray:
    """Uniforms ``u`` in [0, 1) mapped onto [low, high), as ``Generator.uniform`` maps them."""
    return bounds[0] + (bounds[1] - bounds[0]) * u


@dataclass(frozen=True)
class EpisodeDraws:
    """New episodes of a sampler as arrays, one row each: what their ``Scenario`` objects hold.

    ``params``: name -> (m,) values at t = 0; ``reference``: the rows' references;
    ``z_init`` (m,); the parameter steps: times ``step_t`` (m, s; increasing, inf where a row
    has fewer), the parameter ``step_param[step_which]`` and its new value ``step_value``."""

    name: str
    plant: str
    duration: float
    params: dict[str, np.ndarray]
    reference: SmoothTerms
    z_init: np.ndarray
    step_t: np.ndarray
    step_param: tuple[str, ...]
    step_which: np.ndarray
    step_value: np.ndarray

    def __len__(self) -> int:
        return len(self.z_init)

    def scenario(self, k: int) -> Scenario:
        """Row ``k`` as a ``Scenario`` (validated as every ``Scenario`` is)."""
        steps = tuple(ParamStep(float(t), {self.step_param[j]: float(v)})
                      for t, j, v in zip(self.step_t[k], self.step_which[k], self.step_value[k], strict=True)
                      if np.isfinite(t))
        return Scenario(name=self.name, plant=self.plant, reference=self.reference.reference(k),
                        duration=self.duration, params={n: float(v[k]) for n, v in self.params.items()},
                        schedule=steps, z_init=float(self.z_init[k]))


def holding_pressure(plant: str, y: Any, ms: float) -> float:
    """Largest equilibrium pressure (thesis 4.48) over outputs ``y`` with mass ``ms``, Pa."""
    return float(holding_pressures(plant, np.asarray(y, dtype=float).reshape(1, -1), np.array([ms]))[0])


def holding_pressures(plant: str, y: np.ndarray, ms: np.ndarray) -> np.ndarray:
    """``holding_pressure`` of each row: outputs ``y`` (m, k), masses ``ms`` (m,); the other
    parameters Table 4.1's."""
    table = fast.param_table(_TABLE, len(ms), {"ms": ms})
    par = fast.par_columns(table[:, :, None])
    z = plant_kind(plant).to_length(y, par)
    pl = Plant(load=plant_kind(plant).load)
    return np.max(pl.equilibrium_pressure(z, par), axis=1)


@dataclass(frozen=True)
class HoldableRandomScenario(RandomScenario):
    """``RandomScenario`` whose supply pressure always suffices to hold the reference.

    Args (beyond ``RandomScenario``'s):
        margin: ps >= margin * (largest holding pressure of the reference at the heaviest mass).
        ps_initial: supply pressure at t = 0 before the margin rule, Pa (3 atm, Table 4.1).
    """

    margin: float = 1.15
    ps_initial: float = 3 * ATM

    def draw(self, rngs: Sequence[np.random.Generator]) -> EpisodeDraws:
        d = super().draw(rngs)
        lo, hi = d.reference.bounds()
        is_ms = d.step_which == d.step_param.index("ms")
        steps_ms = np.where(is_ms & np.isfinite(d.step_t), d.step_value, -np.inf)
        heaviest = np.maximum(d.params["ms"], steps_ms.max(axis=1, initial=-np.inf))
        need = self.margin * holding_pressures(self.plant, np.linspace(lo, hi, 9, axis=1), heaviest)
        is_ps = d.step_which == d.step_param.index("ps")
        value = np.where(is_ps, np.maximum(d.step_value, need[:, None]), d.step_value)
        params = {**d.params, "ps": np.maximum(self.ps_initial, need)}
        return replace(d, params=params, step_value=value)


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
