"""The shared single-plant Gymnasium env; ``length.py`` and ``joint.py`` fix the plant kind.

The env is the one-plant case of the batched env: both check options and actions and build
``info`` with ``pma_gym.envs.engine``, hold their episodes' state, parameters, schedule,
reference and rig in ``pma_gym.envs.rows.Rows`` (here one row, row 0), and step with
``pma_gym.envs.backend``'s stepper (integrator, then the rules of ``pma_gym.envs.rules``; its
compiled one-plant call). This class adds the Gymnasium interface and the scalar ``info``; it
keeps row 0's step state as Python floats for the one-plant call.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pma_gym.envs import rules
from pma_gym.envs.backend import select_backend, stepper
from pma_gym.envs.engine import check_options, check_seed, one_action, step_info
from pma_gym.envs.episode import EnvSettings, pick_scenario, start_episode
from pma_gym.envs.rows import Rows
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS, PlantKind
from pma_gym.scenarios import Scenario, get_scenario

OBS_NAMES = rules.OBS_NAMES


class KindName:
    """``plant_kind``: the name of the env's plant kind, on the class and on an env."""

    def __get__(self, env: Any, owner: type) -> str:
        return (owner if env is None else env).kind.name


class PMAEnv(gym.Env):
    """Scenario, reference and info around the shared step; see ``PMALengthEnv`` and
    ``PMAJointEnv`` for the documented interface. The plant kind is the class attribute
    ``kind`` (a ``PlantKind``), or the argument ``plant`` (a ``PlantKind`` or a name of
    ``pma_gym.plants.PLANTS``)."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    kind: PlantKind = PLANTS["length"]
    plant_kind = KindName()

    def __init__(
        self,
        scenario: str | Scenario | Any | None = None,
        friction: str | None = None,
        valve: Any = "thesis",
        dt: float = 1e-3,
        substeps: int = 1,
        u_max: float = 5.0,
        params: Any = None,
        error_weight: float = 1.0,
        effort_weight: float = 1e-3,
        rate_weight: float = 1e-2,
        abs_error_weight: float = 0.0,
        termination_penalty: float = 1.0,
        integrator: Any = "rk4",
        render_mode: str | None = None,
        backend: str = "auto",
        force_law: Any = "thesis",
        sensors: Any = None,
        valve_dynamics: Any = None,
        plant: PlantKind | str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode = {render_mode!r}; valid are {self.metadata['render_modes']} or None"
            )
        self.settings = cfg = EnvSettings(
            plant=self.kind if plant is None else plant, friction=friction, valve=valve, dt=dt,
            substeps=substeps, u_max=u_max, params=params, error_weight=error_weight,
            effort_weight=effort_weight, rate_weight=rate_weight, abs_error_weight=abs_error_weight,
            termination_penalty=termination_penalty, integrator=integrator, force_law=force_law,
            sensors=sensors, valve_dynamics=valve_dynamics)
        self.base_params, self.friction_arg = cfg.base_params, friction
        self.valve, self.integrator = valve, integrator
        self.dt, self.substeps, self.u_max = cfg.dt, cfg.substeps, cfg.u_max
        self.weights, self.termination_penalty = cfg.weights, cfg.termination_penalty
        self.render_mode = render_mode
        self._source = cfg.scenario_source(scenario)
        self.force_law = cfg.law
        self.backend = select_backend(backend, valve, integrator, cfg.law)
        self.kind = cfg.kind
        self._step_fn = stepper(cfg.kind, valve, integrator, self.backend, cfg.law)
        self._scale = cfg.kind.output_scale
        # the step's constant arguments, before and after the per-step ones
        self._consts = ((self.dt, self.substeps),
                        (self._scale, self.u_max, self.weights, self.termination_penalty))
        self._rig = cfg.rig()
        self._rows = Rows(cfg, 1, self._rig)  # the batched core's episode state, one row
        self._par = self._rows.par  # the parameters acting now, packed for the step, and their steps
        self._params_info: tuple[int, dict] = (-1, {})  # info["params"] of the table's version
        self.params: PMAParams | None = None  # the parameters acting now (row 0 of the table)
        #: row 0's reference on steps [lo, hi): (lo, hi, values, the reference and geometry versions
        #: it is of); only the current chunk is kept, so memory stays bounded however long the episode
        self._ref_chunk: tuple[int, int, list, tuple] = (0, 0, [], ())
        self.sensors, self.valve_dynamics = self._rig.sensors, self._rig.valve
        self.obs_names = self._rig.obs_names  # without the rates where no sensor measures them
        self.action_space = spaces.Box(-self.u_max, self.u_max, (1,), dtype=np.float32)
        self.observation_space = spaces.Box(-rules.OBS_BOUND, rules.OBS_BOUND, (len(self.obs_names),),
                                            dtype=np.float32)
        self._renderer = None

    @property
    def scenario(self) -> Scenario | None:
        """The scenario of the current episode (None before a reset succeeded)."""
        return self._rows.scenarios[0]

    @property
    def friction(self) -> str | None:
        """The friction law of the current episode."""
        return self._rows.friction_names[0]

    @property
    def t(self) -> float:
        """Time since the start of the episode, s."""
        return self._k * self.dt

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=check_seed(seed))
        _, options = check_options(options, 1, batched=False)
        source = self._source
        if "scenario" in options:
            source = get_scenario(options["scenario"], self.plant_kind)
        rows = self._rows
        rows.scenarios[0] = None  # a failed reset leaves no episode to step
        ep = start_episode(self.settings, pick_scenario(source, self.np_random), options.get("state"))
        rows.rngs[0] = self.np_random
        rows.start(0, ep)
        rows.reset_rig()
        # row 0's step state as Python values, for the one-plant call
        self._n_steps, self._karnopp = ep.n_steps, bool(rows.is_karnopp[0])
        self._names = (rows.friction_names[0], rows.scenario_names[0])  # info["friction"], info["scenario"]
        self._k, self._u, self._reason = 0, 0.0, None
        self.state = ep.state
        obs, info = self._advance(0.0, at_reset=True)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any):
        u = one_action(action, self.u_max)
        if self.scenario is None:
            raise RuntimeError("call reset() before step()")
        if self._reason is not None:  # never continue silently from a state outside the model's validity
            raise RuntimeError(f"the episode terminated ({self._reason}); call reset() before step()")
        obs, info = self._advance(u, at_reset=False)
        if self.render_mode == "human":
            self.render()
        return obs, self._reward, self._reason is not None, self._truncated, info

    # ------------------------------------------------------------------ internals
    def _advance(self, u: float, at_reset: bool) -> tuple[np.ndarray, dict]:
        """The shared step from the current state (``at_reset``: report the state as it is)."""
        u_prev, self._u = self._u, u
        k = self._k if at_reset else self._k + 1
        t, table = k * self.dt, self._par.table
        c_step = table if at_reset else self._par.advance(t)  # new values act from the step's end on
        rows, rig = self._rows, self._rig
        if self._params_info[0] != self._par.version:  # a reset or a parameter step
            self.params = self._par.params[0]
            self._params_info = (self._par.version, self.params.as_dict())
            if self._ref_chunk[3] != (rows.ref.version, self._par.geometry_version):  # a new reference
                self._ref_chunk = (0, 0, [], ())
        lo, hi, chunk, _ = self._ref_chunk
        if not lo <= k < hi:
            lo, hi, chunk = rows.reference_chunk(k, self.dt)
            self._ref_chunk = (lo, hi, chunk, (rows.ref.version, self._par.geometry_version))
        ref = chunk[k - lo]
        u_plant = u if rig.ideal_valve or at_reset else float(rig.valve_voltage(np.array([u]))[0])
        out = self._step_fn.single(*self.state, u, u_prev, u_plant, c_step, table, *self._consts[0],
                                   self._karnopp, at_reset, k, self._n_steps, *ref[0], *self._consts[1])
        code, stuck, p, z, zdot, zddot, y, error, reward, _, truncated, obs = out
        self._k, self.state = k, (p, z, zdot)
        self._reason = rules.REASONS[code]
        self._reward, self._truncated = float(reward), bool(truncated)
        readings = None
        if rig.measured:  # the policy sees the readings
            args = (np.array([p]), np.array([y]), np.array(ref[0])[:, None], np.array([u]))
            obs, p_m, y_m = rows.observe_reset(np.array([0]), *args) if at_reset else rows.observe(*args)
            obs, readings = obs[0], (float(p_m[0]), float(y_m[0]))
        info = step_info(self.kind, t, p, z, zdot, zddot, y, error, ref[1], ref[0],
                         dict(self._params_info[1]), self.params, bool(stuck), u, *self._names,
                         None if rig.ideal_valve else u_plant, readings)
        if rig.drawn:  # the figures of the rig drawn for this episode
            info["rig"] = {k: v[0].item() for k, v in rig.figures(slice(0, 1)).items()}
        if self._reason is not None:
            info["termination_reason"] = self._reason
        return obs, info

    def output(self, z: float, zdot: float) -> tuple[float, float]:
        """Plant output and its rate: (z, zdot) for the length plant, (alpha, alpha_dot) for the joint."""
        return float(self.kind.output(z, self.params)), float(self.kind.output_rate(z, zdot, self.params))

    def reference(self, t: float) -> tuple[tuple, tuple]:
        """Reference at t in output units and in length units (both with three derivatives)."""
        r = tuple(self._rows.ref.grid(0, np.array([float(t)]))[:, 0].tolist())
        return r, tuple(float(v) for v in self.kind.reference_to_length(*r, self.params))

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to gym.make")
            return None
        from pma_gym.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.kind, self.render_mode)
        return self._renderer.draw(self)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
