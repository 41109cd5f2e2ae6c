"""Scenarios: initial state, reference and a schedule of parameter steps (docs/model.md section 3).

A ``Scenario`` is a fixed, fully specified episode. A ``ScenarioSampler`` draws a new scenario
from the env's random generator at every reset (domain randomisation for training, the held-out
benchmark set).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pma_gym.model.muscle import FORCE_LAWS, resolve_force_law
from pma_gym.model.plant import equilibrium_pressure
from pma_gym.params import PARAM_NAMES, PMAParams
from pma_gym.plants import PLANTS, supporting
from pma_gym.references import Reference
from pma_gym.validation import is_number

#: the parameters a schedule may step (docs/model.md 3)
SCHEDULABLE = ("ms", "ps", "T", "zdot_thr", "F_thr", "C", "K")


@dataclass(frozen=True)
class ParamStep:
    """At time ``t`` [s] set the parameters in ``changes`` (name -> value) until the next step."""

    t: float
    changes: Mapping[str, float]

    def __post_init__(self) -> None:
        if not (is_number(self.t) and np.isfinite(self.t) and self.t >= 0):
            raise ValueError(f"ParamStep.t = {self.t!r} s must be finite and >= 0")
        if not isinstance(self.changes, Mapping):
            raise ValueError(
                f"ParamStep.changes = {self.changes!r} must be a mapping of parameter name -> value"
            )
        bad = sorted(set(self.changes) - set(SCHEDULABLE))
        if bad:
            raise ValueError(
                f"ParamStep changes unknown parameter(s) {bad}; schedulable are {list(SCHEDULABLE)}"
            )
        for name, value in self.changes.items():
            if not (is_number(value) and np.isfinite(value)):
                raise ValueError(f"ParamStep.changes[{name!r}] = {value!r} must be a finite number")


@dataclass(frozen=True)
class Scenario:
    """One episode: plant kind, reference (output units), parameters and their schedule.

    Args:
        name: identifier, e.g. ``"thesis-6"``.
        plant: ``"length"`` (vertical load, output z in m) or ``"joint"`` (output alpha in rad).
        reference: desired output with three derivatives (``pma_gym.references``).
        duration: episode length [s]; the env truncates there.
        params: overrides of the ``PMAParams`` defaults at t = 0.
        schedule: parameter steps, times strictly increasing and inside ``[0, duration]``.
        z_init: initial length [m]; the episode starts at rest with the equilibrium pressure.
        friction: friction law the scenario was defined with (``None``: the env's choice).
        force_law: the muscle force law whose working range the scenario lies in (``"thesis"``
            or ``"physical"``); an env runs it only with that law.
    """

    name: str
    plant: str
    reference: Reference
    duration: float = 9.0
    params: Mapping[str, float] = field(default_factory=dict)
    schedule: tuple[ParamStep, ...] = ()
    z_init: float = 0.065
    friction: str | None = None
    description: str = ""
    force_law: str = "thesis"

    def __post_init__(self) -> None:
        valid = supporting("one_muscle")
        if self.plant not in valid:
            raise ValueError(f"Scenario.plant = {self.plant!r}; valid plants are {list(valid)}")
        if not (is_number(self.duration) and np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"Scenario.duration = {self.duration!r} s must be positive")
        if not isinstance(self.reference, Reference):
            raise ValueError(
                f"Scenario.reference = {self.reference!r} must be a pma_gym.references.Reference"
            )
        bad = sorted(set(self.params) - set(PARAM_NAMES))
        if bad:
            raise ValueError(f"Scenario.params has unknown name(s) {bad}; valid are {list(PARAM_NAMES)}")
        not_steps = [s for s in self.schedule if not isinstance(s, ParamStep)]
        if not_steps:
            raise ValueError(f"Scenario.schedule entries {not_steps!r} are not ParamStep objects")
        times = [s.t for s in self.schedule]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError(f"Scenario schedule times {times} must be strictly increasing")
        if times and times[-1] > self.duration:
            raise ValueError(
                f"Scenario schedule time {times[-1]!r} s lies after the duration {self.duration!r} s"
            )
        if self.friction is not None and self.friction not in ("karnopp", "viscous"):
            raise ValueError(f"Scenario.friction = {self.friction!r}; valid are ['karnopp', 'viscous']")
        if self.force_law not in FORCE_LAWS:
            raise ValueError(f"Scenario.force_law = {self.force_law!r}; valid are {sorted(FORCE_LAWS)}")
        try:
            p = self.initial_params()  # validates the values too
        except ValueError as exc:
            raise ValueError(f"Scenario {self.name!r}: params: {exc}") from None
        later = p
        for step in self.schedule:  # every parameter set the schedule reaches must be valid
            try:
                later = later.with_changes(**step.changes)
            except ValueError as exc:
                raise ValueError(
                    f"Scenario {self.name!r}: schedule step at t = {step.t!r} s: {exc}"
                ) from None
        check_initial_length(self.z_init, self.plant, p, f"Scenario.z_init ({self.name!r})", self.force_law)
        self._check_reference(p)

    def _check_reference(self, p: PMAParams) -> None:
        """The reference must be finite and stay inside the working range over the episode
        (sampled on a 1 ms grid; docs/model.md 1.2-1.3): a wrong unit (mm for m, degrees for rad)
        fails here."""
        t = np.linspace(0.0, self.duration, int(min(self.duration * 1000, 100_000)) + 1)
        y = np.broadcast_to(np.asarray(self.reference(t)[0], dtype=float), t.shape)
        if not np.all(np.isfinite(y)):
            raise ValueError(f"Scenario {self.name!r}: reference not finite on [0, {self.duration!r}] s "
                             "(all values must be finite numbers)")
        lo, hi = float(y.min()), float(y.max())
        z_lo, z_hi = (float(v) for v in resolve_force_law(self.force_law).lengths(p))
        kind = PLANTS[self.plant]
        y_lo, y_hi, allowed = kind.reference_range(z_lo, z_hi, p)
        if not (y_lo < lo and hi < y_hi):
            raise ValueError(
                f"Scenario {self.name!r}: its reference spans [{lo:g}, {hi:g}] {kind.output_unit}, outside "
                f"the working range of the {self.plant} plant {allowed}"
            )

    def initial_params(self, base: PMAParams | None = None) -> PMAParams:
        """Parameters at t = 0: ``base`` (default: Table 4.1) with this scenario's overrides."""
        return (base or PMAParams()).with_changes(**self.params)

    def step_times(self) -> list[float]:
        return [s.t for s in self.schedule]


def check_initial_length(z: Any, plant: str, params: PMAParams, what: str, force_law: Any = "thesis") -> None:
    """ValueError unless length ``z`` lies strictly inside the plant's working range (docs/model.md 1.2-1.3;
    the force law's lengths) and the equilibrium pressure there (4.48) is a positive pressure."""
    law = resolve_force_law(force_law)
    z_lo, z_hi = law.lengths(params)
    lo = float(np.max(z_lo))
    kind = PLANTS[plant]
    hi = float(np.min(kind.top_length(z_hi, params)))
    if not (is_number(z) and lo < z < hi):
        raise ValueError(
            f"{what} = {z!r} m lies outside the working range of the {plant} plant "
            f"({lo:g}, {hi:g}) m, i.e. (z_min, {kind.edge_name(law.name)})"
        )
    load = kind.load_force(z, params)
    p = equilibrium_pressure(z, load, params, law)
    if not (np.all(np.isfinite(p)) and np.all(p > 0)):
        raise ValueError(
            f"{what} = {z!r} m needs an equilibrium pressure of {np.asarray(p).tolist()} Pa (eq. 4.48), "
            "which is not a positive pressure: the load cannot be held there with these parameters"
        )


class ScenarioSampler:
    """Draws a scenario from a generator at each reset. Subclasses implement ``sample``."""

    plant: str
    name: str

    def sample(self, rng: np.random.Generator) -> Scenario:  # pragma: no cover - interface
        raise NotImplementedError

