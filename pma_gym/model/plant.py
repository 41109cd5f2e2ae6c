"""The composed plant: state derivative and integrator step (thesis 4.27-4.33, docs/model.md 1.2-1.5).

State ``(p, z, zdot)``: absolute muscle pressure [Pa], muscle length [m], its rate [m/s]; each
an array of any (common) batch shape. The load, valve and friction law are chosen by name or
passed as functions with the signatures of the registries in ``load``, ``valve``, ``friction``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pma_gym.model import ops
from pma_gym.model.friction import FRICTIONS
from pma_gym.model.integrators import INTEGRATORS
from pma_gym.model.load import LOADS
from pma_gym.model.muscle import THESIS_LAW, ForceLaw, elastic_force, pressure_rate, resolve_force_law
from pma_gym.model.valve import VALVES
from pma_gym.params import PMAParams
from pma_gym.validation import resolve


def net_force(load_force: Any, muscle_force: Any, z: Any, params: PMAParams) -> Any:
    """F_net = F_load - Fm - Fe (thesis eq. 4.9 without friction), N; + elongates. ``muscle_force``
    is the force law's Fm(p, z) at the state."""
    return load_force - muscle_force - elastic_force(z, params)


def slip_acceleration(f_net: Any, zdot: Any, params: PMAParams) -> Any:
    """zddot = (F_net - C*zdot)/ms in slip (thesis eq. 4.27), m/s^2: the one place it is written."""
    return (f_net - params.C * zdot) / params.ms


def state_derivative(
    p: Any, z: Any, zdot: Any, mdot: Any, f_net: Any, stuck: Any, params: PMAParams
) -> tuple[Any, Any, Any]:
    """(pdot, zdot, zddot) of the plant (thesis 4.6, 4.27; stick phase 4.30-4.33).

    In slip zddot = (F_net - C*zdot)/ms; in stick the length is held (zdot = zddot = 0) and only
    the pressure evolves.
    """
    moving = np.logical_not(stuck)
    v = ops.where(moving, zdot, 0.0)
    zddot = ops.where(moving, slip_acceleration(f_net, v, params), 0.0)
    return pressure_rate(p, z, v, mdot, params), v, zddot


def equilibrium_pressure(z: Any, load_force: Any, params: PMAParams, force_law: ForceLaw = THESIS_LAW) -> Any:
    """Pressure that holds length z at rest, p = (F_load - K*z)/(dFm/dp) + p0 (thesis eq. 4.48,
    where dFm/dp = dV/dz), Pa."""
    return force_law.equilibrium_pressure(z, load_force, params)


def _part(kind: str, value: Any, registry: dict[str, Any]) -> Any:
    """A model part by name, or a callable passed through."""
    return resolve(value, registry, callable, f"unknown {kind} {{value!r}}; valid names are {{names}}")


@dataclass(frozen=True)
class Plant:
    """Valve + muscle + load + friction, integrated with a fixed step.

    Args:
        load: ``"vertical"`` or ``"joint"``, or a function ``(z, params) -> F_load``.
        valve: ``"thesis"`` or ``"physical"``, or a function ``(u, p, params) -> mdot``.
        friction: ``"karnopp"`` or ``"viscous"``, or a stick test ``(zdot, F_net, params) -> bool``.
        integrator: ``"rk4"`` (default) or ``"euler"``.
        force_law: ``"thesis"`` (4.12, default) or ``"physical"`` (virtual work), or a ``ForceLaw``.

    The Karnopp mode is decided at the start of every integration (sub-)step from the state
    there and held through the step; in stick the velocity is set to zero (docs/model.md 1.4).
    """

    load: Any = "vertical"
    valve: Any = "thesis"
    friction: Any = "karnopp"
    integrator: Any = "rk4"
    force_law: Any = "thesis"
    _fns: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._fns.update(
            load=_part("load", self.load, LOADS),
            valve=_part("valve", self.valve, VALVES),
            friction=_part("friction", self.friction, FRICTIONS),
            integrator=_part("integrator", self.integrator, INTEGRATORS),
            law=resolve_force_law(self.force_law),
        )

    @property
    def load_force(self) -> Callable[[Any, PMAParams], Any]:
        return self._fns["load"]

    @property
    def mass_flow(self) -> Callable[[Any, Any, PMAParams], Any]:
        return self._fns["valve"]

    @property
    def law(self) -> ForceLaw:
        return self._fns["law"]

    def net_force(self, p: Any, z: Any, params: PMAParams) -> Any:
        """F_net = F_load - Fm - Fe at the state, N."""
        return net_force(self.load_force(z, params), self.law.force(p, z, params), z, params)

    def stuck(self, p: Any, z: Any, zdot: Any, params: PMAParams) -> Any:
        """Whether the friction law holds the load at this state."""
        return self._fns["friction"](zdot, self.net_force(p, z, params), params)

    def acceleration(self, p: Any, z: Any, zdot: Any, params: PMAParams) -> Any:
        """The plant's own zddot at the state: zero in stick (what the thesis controller measures)."""
        f_net = self.net_force(p, z, params)
        stuck = self._fns["friction"](zdot, f_net, params)
        return np.where(stuck, 0.0, slip_acceleration(f_net, zdot, params))

    def equilibrium_pressure(self, z: Any, params: PMAParams) -> Any:
        """Static equilibrium pressure at length z (thesis eq. 4.48), Pa."""
        return equilibrium_pressure(z, self.load_force(z, params), params, self.law)

    def derivative(self, p: Any, z: Any, zdot: Any, u: Any, params: PMAParams, stuck: Any = False):
        """(pdot, zdot, zddot) for voltage u, with the friction mode ``stuck`` given."""
        return state_derivative(p, z, zdot, self.mass_flow(u, p, params), self.net_force(p, z, params), stuck,
                                params)

    def step(
        self, p: Any, z: Any, zdot: Any, u: Any, params: PMAParams, dt: float, substeps: int = 1
    ) -> tuple[Any, Any, Any]:
        """Advance the state by ``dt`` with voltage ``u`` held (zero-order hold), in ``substeps``."""
        h = dt / substeps
        step = self._fns["integrator"]
        mass_flow, friction, f_net_at = self.mass_flow, self._fns["friction"], self.net_force
        for _ in range(substeps):
            f_net = f_net_at(p, z, params)  # the stick test's net force is the first stage's too
            stuck = friction(zdot, f_net, params)  # Plant.stuck
            zdot = np.where(stuck, 0.0, zdot)
            start = (p, z, zdot)

            def f(y, s=stuck, start=start, f_net=f_net):  # Plant.derivative
                fn = f_net if y is start else f_net_at(y[0], y[1], params)
                return state_derivative(*y, mass_flow(u, y[0], params), fn, s, params)

            p, z, zdot = step(f, start, h)
        return p, z, zdot
