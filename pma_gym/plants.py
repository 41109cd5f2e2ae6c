"""The table of plants: one row per plant kind, and what each kind does differently.

Code asks the kind (``plant_kind(name)``, ``PLANTS[name]``, ``plant_of_env_id(env_id)``) for its
layout, env ids, load model, output map and the working range's edge, never compares the kind's
name: that is the one place where a new plant is described.

Every kind is a ``Plant``: its state, action and observation names, its env classes, its named
scenarios and training sampler, and the capabilities that only some kinds have (``supporting``
lists the kinds that have one, ``require`` refuses the others by name). ``PlantKind`` is the
one-muscle kind (the length and joint plants); ``AntagonistKind`` the antagonistic joint.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from pma_gym.model import load as _load
from pma_gym.params import PMAParams


def _length_range(z_lo: float, z_hi: float, params: PMAParams) -> tuple[float, float, str]:
    """The outputs a length reference may take: the force law's lengths (z_lo, z_hi)."""
    return z_lo, z_hi, f"({z_lo:g}, {z_hi:g}) m"


def _angle_range(z_lo: float, z_hi: float, params: PMAParams) -> tuple[float, float, str]:
    """The angles a joint reference may take: alpha = 0 at z0, alpha(z_min) at full contraction (4.42)."""
    alpha_max = float(_load.joint_angle(z_lo, params))
    return 0.0, alpha_max, f"(0, {alpha_max:.4g}) rad, i.e. lengths in (z_min, z0)"


def _imported(path: str) -> Any:
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


class Plant:
    """What every plant kind answers. Subclasses define the fields below.

    Attributes:
        name: the key in ``PLANTS``; env_id: the registered Gymnasium id; ``entry_point`` /
            ``vector_entry_point``: its single and batched env classes.
        state_names, action_names, obs_names: the state, the action and the observation entries.
        scenario_module: the module whose ``catalogue(plant)``, ``make_sampler(plant, kwargs)`` and
            ``evaluation_set(sampler, n, seed)`` give its named scenarios, training sampler and
            fixed evaluation set.
        Capabilities (False unless a kind has it; ``supporting`` / ``require`` ask for them):
        ``one_muscle``: episodes are ``pma_gym.scenarios.Scenario``s of one muscle, for its
        controllers, observers, sensors and rl-zoo export; ``identifiable``: ``pma-gym excite`` /
        ``identify`` fit it; ``residual_agents``: agents can learn on top of its nominal flatness
        controller.
    """

    name: str
    env_id: str
    entry_point: str
    vector_entry_point: str
    state_names: ClassVar[tuple[str, ...]] = ()
    action_names: ClassVar[tuple[str, ...]] = ()
    obs_names: ClassVar[tuple[str, ...]] = ()
    scenario_module: ClassVar[str] = ""
    one_muscle: ClassVar[bool] = False
    identifiable: ClassVar[bool] = False
    residual_agents: ClassVar[bool] = False

    @property
    def action_size(self) -> int:
        """The number of action entries (valve voltages)."""
        return len(self.action_names)

    @property
    def state_size(self) -> int:
        return len(self.state_names)

    def env_class(self) -> type:
        """The single-plant env class (``entry_point``), imported on first use."""
        return _imported(self.entry_point)

    def vector_class(self) -> type:
        """The batched env class (``vector_entry_point``), imported on first use."""
        return _imported(self.vector_entry_point)

    def scenarios(self) -> dict[str, Any]:
        """The kind's named scenarios (name -> what its env's ``scenario`` takes)."""
        return self._scenario_module().catalogue(self.name)

    def training_sampler(self, kwargs: dict | None = None) -> Any:
        """What its env's ``scenario`` takes to draw a training episode at each reset (``kwargs``:
        the YAML ``scenario:`` settings)."""
        return self._scenario_module().make_sampler(self.name, kwargs)

    def evaluation_set(self, sampler: Any, n: int, seed: int) -> Any:
        """``n`` episodes drawn once from ``sampler`` (seeded ``seed``), run in turn at each reset."""
        return self._scenario_module().evaluation_set(sampler, n, seed)

    def _scenario_module(self) -> Any:
        # named, not imported here: the scenarios import this table
        return importlib.import_module(self.scenario_module)


@dataclass(frozen=True)
class PlantKind(Plant):
    """What distinguishes one one-muscle plant kind from the other.

    Attributes:
        name: ``"length"`` (a mass lifted vertically) or ``"joint"`` (the lower link of a joint).
        env_id: the registered Gymnasium id; ``entry_point`` / ``vector_entry_point`` its classes.
        load: the load model's registry name (``pma_gym.model.load.LOADS``), or its load force
            F_load(z, params) itself (a kind defined outside this table).
        output_scale: (y centre, y span, y', y'', y''', error) that scale the observation entries.
        settling_band: the error band of the onset and recovery metrics, output units.
        output_unit: the unit of the output y.
        output: y(z, params), the output map (array code, compiled by the numba backend too).
        output_rate: y'(z, z', params).
        to_length: z(y, params), the inverse of ``output``.
        reference_to_length: (y, y', y'', y''') -> (z, z', z'', z''') for ``params`` (chain rule).
        reference_range: (z_lo, z_hi, params) -> (lowest, highest output, its text): the open
            interval of outputs a scenario's reference must stay in, for the force law's lengths.
        load_force_rate: dF_load/dt(z, z', params), or None where the load force is constant.
        straightens: the working range ends where the joint straightens, at z0 (termination
            ``joint_straight``), below the force law's own upper edge.
        output_key: the output's name in a recording and in ``info`` beside ``z`` (``"z"``, ``"alpha"``).
        output_name, axis_label: how the plots name the output; ``plot_scale`` and ``plot_unit``
            the factor and unit they draw it in.
        train_mass: the default range of the load mass ms [kg] of the training episodes.
        output_sensor: (resolution, noise) of the realistic rig's 12 bit output sensor
            (``Sensors.realistic``): 0.1 m or one turn over 4096 counts.
        scene: the picture ``pma_gym.render`` draws of it.
    """

    name: str
    env_id: str
    entry_point: str
    vector_entry_point: str
    load: str | Callable[..., Any]
    output_scale: tuple[float, float, float, float, float, float]
    settling_band: float
    output_unit: str
    output: Callable[..., Any]
    output_rate: Callable[..., Any]
    to_length: Callable[..., Any]
    reference_to_length: Callable[..., tuple]
    reference_range: Callable[[float, float, PMAParams], tuple[float, float, str]]
    load_force_rate: Callable[..., Any] | None
    straightens: bool
    output_key: str
    output_name: str
    axis_label: str
    plot_scale: float
    plot_unit: str
    train_mass: tuple[float, float]
    output_sensor: tuple[float, float]
    scene: str

    state_names: ClassVar[tuple[str, ...]] = ("p", "z", "zdot")
    action_names: ClassVar[tuple[str, ...]] = ("u",)
    one_muscle: ClassVar[bool] = True
    identifiable: ClassVar[bool] = True
    residual_agents: ClassVar[bool] = True

    obs_names: ClassVar[tuple[str, ...]] = (
        "pressure", "output", "output_rate", "error", "ref", "ref_d1", "ref_d2", "ref_d3", "last_action",
    )
    scenario_module: ClassVar[str] = "pma_gym.scenarios"

    @property
    def load_force(self) -> Callable[[Any, PMAParams], Any]:
        """The load force F_load(z, params) of the kind's load model, N."""
        return self.load if callable(self.load) else _load.LOADS[self.load]

    @property
    def output_is_length(self) -> bool:
        """Whether the output is the length itself (a reference needs no mapping to length)."""
        return self.output is _load.length_output

    def top_length(self, z_hi: Any, params: PMAParams) -> Any:
        """The working range's upper edge given the force law's ``z_hi``: z0 where it is lower for
        a joint (it straightens there), else ``z_hi``."""
        return np.minimum(params.z0, z_hi) if self.straightens else z_hi

    def edge_name(self, law_name: str) -> str:
        """How an error message names the working range's upper edge for force law ``law_name``."""
        if self.straightens:
            return "z0"
        return "min(z_max, h/sqrt(3))" if law_name == "thesis" else "z_max"

    def upper_edge(self, params: PMAParams) -> Any:
        """The length a recording of this plant must stay below: z0 for the joint, else z_upper."""
        return params.z0 if self.straightens else params.z_upper


@dataclass(frozen=True)
class AntagonistKind(Plant):
    """The antagonistic joint: two muscles on a pulley, two valves (``pma_gym.envs.antagonist``).
    Its episodes are ``pma_gym.antagonist_runs.Run``s (``pma_gym.scenarios.antagonist``)."""

    name: str
    env_id: str
    entry_point: str
    vector_entry_point: str

    state_names: ClassVar[tuple[str, ...]] = ("theta", "omega", "p1", "p2")
    action_names: ClassVar[tuple[str, ...]] = ("u1", "u2")

    obs_names: ClassVar[tuple[str, ...]] = (
        "p1", "p2", "theta", "omega", "theta_ref", "theta_ref_d1", "theta_ref_d2", "theta_ref_d3",
        "sigma_ref", "sigma_ref_d1", "u1", "u2",
    )
    scenario_module: ClassVar[str] = "pma_gym.scenarios.antagonist"


PLANTS: dict[str, Plant] = {
    "length": PlantKind(
        "length", "pma_gym/PMALength-v0", "pma_gym.envs:PMALengthEnv",
        "pma_gym.envs.vector:PMALengthVectorEnv", "vertical", (0.065, 0.015, 0.02, 0.1, 1.0, 0.005),
        1e-4, "m",
        output=_load.length_output, output_rate=_load.length_output_rate, to_length=_load.length_output,
        reference_to_length=_load.length_derivatives, reference_range=_length_range, load_force_rate=None,
        straightens=False,
        output_key="z",
        output_name="length z", axis_label="length z [mm]", plot_scale=1e3, plot_unit="mm",
        train_mass=(0.5, 1.5), output_sensor=(0.1 / 4096, 0.5 * 0.1 / 4096), scene="hanging mass",
    ),
    "joint": PlantKind(
        "joint", "pma_gym/PMAJoint-v0", "pma_gym.envs:PMAJointEnv",
        "pma_gym.envs.vector:PMAJointVectorEnv", "joint", (0.75, 0.75, 1.0, 5.0, 25.0, 0.2), 1e-2, "rad",
        output=_load.joint_angle, output_rate=_load.joint_angle_rate, to_length=_load.joint_length,
        reference_to_length=_load.angle_to_length_derivatives, reference_range=_angle_range,
        load_force_rate=_load.joint_external_force_rate, straightens=True,
        output_key="alpha",
        output_name="angle alpha", axis_label="joint angle [rad]", plot_scale=1.0, plot_unit="rad",
        train_mass=(0.5, 1.0), output_sensor=(2 * np.pi / 4096, 0.0), scene="joint",
    ),
    "antagonist": AntagonistKind(
        "antagonist", "pma_gym/PMAAntagonist-v0", "pma_gym.envs.antagonist:PMAAntagonistEnv",
        "pma_gym.envs.antagonist:PMAAntagonistVectorEnv",
    ),
}
ENV_IDS: dict[str, str] = {kind.env_id: name for name, kind in PLANTS.items()}
_BY_LOAD: dict[str, PlantKind] = {kind.load: kind for kind in PLANTS.values() if isinstance(kind, PlantKind)}


def plant_kind(name: str) -> Any:
    """The row of ``PLANTS`` for ``name``, or a ValueError naming the valid kinds."""
    if not isinstance(name, str) or name not in PLANTS:
        raise ValueError(f"plant = {name!r}; valid plants are {sorted(PLANTS)}")
    return PLANTS[name]


def supporting(capability: str) -> tuple[str, ...]:
    """The names of the kinds in ``PLANTS`` that have ``capability`` (a ``Plant`` flag)."""
    return tuple(name for name, kind in PLANTS.items() if getattr(kind, capability))


def require(plant: Any, capability: str, purpose: str) -> Any:
    """The kind ``plant`` (a name or a ``Plant``) if it has ``capability``; else a ValueError naming
    the kinds that have it (``purpose``: what needs it, for the message)."""
    kind = plant if isinstance(plant, Plant) else plant_kind(plant)
    if not getattr(kind, capability):
        raise ValueError(f"plant = {kind.name!r} is not supported by {purpose}; "
                         f"supported plants are {list(supporting(capability))}")
    return kind


def plant_of_load(load: str | PlantKind) -> PlantKind:
    """The row of ``PLANTS`` whose load model is ``load``, or a ValueError naming the valid loads; a
    ``PlantKind`` stands for itself (a kind made outside the table brings its own load)."""
    if isinstance(load, PlantKind):
        return load
    if not isinstance(load, str) or load not in _BY_LOAD:
        raise ValueError(f"load = {load!r}; valid loads are {sorted(_BY_LOAD)}")
    return _BY_LOAD[load]


def plant_of_env_id(env_id: str) -> Any:
    """The row of ``PLANTS`` for a registered env id, or a ValueError naming the valid ids."""
    if env_id not in ENV_IDS:
        raise ValueError(f"env id {env_id!r}; valid ids are {sorted(ENV_IDS)}")
    return PLANTS[ENV_IDS[env_id]]
