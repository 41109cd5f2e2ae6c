"""The shared single-plant Gymnasium env; ``length.py`` and ``joint.py`` fix the load."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from pma_gym.model import fast
from pma_gym.model.load import angle_to_length_derivatives, joint_angle, joint_angle_rate
from pma_gym.model.plant import Plant
from pma_gym.params import PMAParams
from pma_gym.scenarios import DEFAULT_SCENARIO, Scenario, ScenarioSampler, check_initial_length, get_scenario
from pma_gym.validation import check_positive

# Observation scaling: (centre, half-range) of each entry, per plant. Chosen so that the working
# range and the thesis references land in about [-1, 1]; the Box is [-OBS_BOUND, OBS_BOUND].
P_CENTRE, P_SPAN = 3.0e5, 2.0e5  # Pa
OUTPUT_SCALE = {
    #         y centre, y span, y', y'', y''', error
    "length": (0.065, 0.015, 0.02, 0.1, 1.0, 0.005),
    "joint": (0.75, 0.75, 1.0, 5.0, 25.0, 0.2),
}
OBS_BOUND = 10.0
OBS_NAMES = (
    "pressure", "output", "output_rate", "error", "ref", "ref_d1", "ref_d2", "ref_d3", "last_action",
)


def _bound(v: float) -> float:
    """``np.clip(np.nan_to_num(v, nan=0, posinf=B, neginf=-B), -B, B)`` on one float, B = OBS_BOUND."""
    if v != v:
        return 0.0
    return min(max(v, -OBS_BOUND), OBS_BOUND)


def observation_entries(
    p: float, y: float, ydot: float, error: float, r0: float, r1: float, r2: float, r3: float, u: float,
    scale: tuple, u_max: float,
) -> tuple:
    """The observation (``OBS_NAMES``) before the cast to float32: scaled, clipped to the Box.

    Plain float arithmetic, so the batched env compiles this same function with numba.
    """
    c, span, s1, s2, s3, se = scale
    return (
        _bound((p - P_CENTRE) / P_SPAN), _bound((y - c) / span), _bound(ydot / s1), _bound(error / se),
        _bound((r0 - c) / span), _bound(r1 / s1), _bound(r2 / s2), _bound(r3 / s3), _bound(u / u_max),
    )


def step_reward(
    error: float, u: float, u_prev: float, terminated: bool, steps_left: int, scale: tuple, u_max: float,
    weights: tuple, penalty: float,
) -> float:
    """-(w_e*(e/e_scale)^2 + w_u*(U/u_max)^2 + w_du*((U - U_prev)/u_max)^2), minus the termination
    penalty per control step left (see the env docstrings). ``error`` is ``info["error"]``."""
    w_e, w_u, w_du = weights
    err = error / scale[5]
    reward = -(w_e * err**2 + w_u * (u / u_max) ** 2 + w_du * ((u - u_prev) / u_max) ** 2)
    if terminated:
        reward -= penalty * steps_left
    return reward


class PMAEnv(gym.Env):
    """Common machinery: scenario handling, integration, observation, reward, termination.

    See ``PMALengthEnv`` and ``PMAJointEnv`` for the documented interface.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}
    plant_kind: str = "length"

    def __init__(
        self,
        scenario: str | Scenario | ScenarioSampler | None = None,
        friction: str | None = None,
        valve: str = "thesis",
        dt: float = 1e-3,
        substeps: int = 1,
        u_max: float = 5.0,
        params: PMAParams | dict | None = None,
        error_weight: float = 1.0,
        effort_weight: float = 1e-3,
        rate_weight: float = 1e-2,
        termination_penalty: float = 1.0,
        integrator: str = "rk4",
        render_mode: str | None = None,
        backend: str = "auto",
    ) -> None:
        check_positive("dt", dt)
        check_positive("substeps", substeps, integer=True)
        check_positive("u_max", u_max)
        for name, w in (("error_weight", error_weight), ("effort_weight", effort_weight),
                        ("rate_weight", rate_weight), ("termination_penalty", termination_penalty)):
            if not (isinstance(w, (int, float)) and np.isfinite(w) and w >= 0):
                raise ValueError(f"{name} = {w!r} is not allowed; it must be a finite number >= 0")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode = {render_mode!r}; valid are {self.metadata['render_modes']} or None"
            )
        if friction is not None and friction not in ("karnopp", "viscous"):
            raise ValueError(f"unknown friction {friction!r}; valid names are ['karnopp', 'viscous']")
        if isinstance(params, dict):
            params = PMAParams().with_changes(**params)
        elif params is not None and not isinstance(params, PMAParams):
            raise ValueError(f"params must be a PMAParams or a dict of overrides, got {params!r}")
        self.base_params = params or PMAParams()
        batched = sorted(k for k, v in self.base_params.as_dict().items() if np.ndim(v) != 0)
        if batched:
            raise ValueError(
                f"params {batched} are arrays; the single env simulates one plant and needs a number "
                "for each (for a batch of plants use pma_gym.envs.vector.PMAVectorEnv)"
            )
        self.friction_arg, self.valve, self.integrator = friction, valve, integrator
        self.dt, self.substeps, self.u_max = float(dt), int(substeps), float(u_max)
        self.weights = (float(error_weight), float(effort_weight), float(rate_weight))
        self.termination_penalty = float(termination_penalty)
        self.render_mode = render_mode
        self._scenario_arg = get_scenario(scenario or DEFAULT_SCENARIO[self.plant_kind], self.plant_kind)
        self._plants: dict[str, Plant] = {}
        load = "vertical" if self.plant_kind == "length" else "joint"
        for fr in ("karnopp", "viscous"):
            self._plants[fr] = Plant(load=load, valve=valve, friction=fr, integrator=integrator)
        self._scale = OUTPUT_SCALE[self.plant_kind]
        # numba kernels compiled from the same model functions (pma_gym.model.fast), or Plant.step
        backend = fast.resolve_backend(backend)
        if backend == "auto":
            compilable = valve in ("thesis", "physical") and integrator in ("rk4", "euler")
            backend = "numba" if fast.HAVE_NUMBA and compilable else "numpy"
        self.backend = backend
        self._kern = fast.kernels(load, valve, integrator) if backend == "numba" else None
        self._single = None  # one compiled call for a whole ordinary step (pma_gym.envs.vector_kernels)
        if backend == "numba":
            from pma_gym.envs.vector_kernels import single_kernel

            self._single = single_kernel(load, valve, integrator)
        self._table = np.zeros((fast.N_PAR, 1))  # the current parameters, packed for the kernels
        self._ref_chunks: dict[int, list] = {}
        self.action_space = spaces.Box(-self.u_max, self.u_max, (1,), dtype=np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (len(OBS_NAMES),), dtype=np.float32)
        self._renderer = None
        self.scenario: Scenario | None = None

    # ------------------------------------------------------------------ scenario
    def _start(self, scenario: Scenario, state: Any | None) -> None:
        self.scenario = scenario
        self.friction = self.friction_arg or scenario.friction or "karnopp"
        self.plant = self._plants[self.friction]
        self.params = scenario.initial_params(self.base_params)
        self._params_info = self.params.as_dict()
        self._karnopp = self.friction == "karnopp"
        self._n_changes = len(scenario.schedule)
        self._ref_chunks = {}
        if self._kern is not None:
            fast.pack_params(self.params, self._table[:, 0])
        self._next_change = 0
        self._k = 0
        self._n_steps = int(round(scenario.duration / self.dt))
        if self._n_steps < 1:
            raise ValueError(
                f"dt = {self.dt!r} s is longer than the scenario {scenario.name!r} "
                f"({scenario.duration!r} s); it must be at most the duration"
            )
        self._terminated = False
        if state is None:
            z = scenario.z_init
            check_initial_length(z, self.plant_kind, self.params, f"scenario {scenario.name!r} z_init")
            p = float(self.plant.equilibrium_pressure(z, self.params))
            state = (p, z, 0.0)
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
        if self._out_of_range(z) is not None:
            lo = self.params.z_min
            hi = self.params.z0 if self.plant_kind == "joint" else self.params.z_upper
            raise ValueError(
                f"options['state'] length z = {z!r} m lies outside the working range "
                f"({float(lo):g}, {float(hi):g}) m of the {self.plant_kind} plant"
            )
        self.state = (p, z, zdot)
        self._u = 0.0

    def _apply_schedule(self, t: float) -> None:
        sched = self.scenario.schedule
        changed = False
        while self._next_change < len(sched) and sched[self._next_change].t <= t + 1e-9:
            self.params = self.params.with_changes(**sched[self._next_change].changes)
            self._next_change += 1
            changed = True
        if changed:
            self._params_info = self.params.as_dict()
            if self._kern is not None:
                fast.pack_params(self.params, self._table[:, 0])

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise ValueError(f"seed = {seed!r} is not allowed; it must be None or an integer >= 0")
            seed = int(seed)
        super().reset(seed=seed)
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"reset options = {options!r} must be a dict or None")
        options = dict(options or {})
        unknown = sorted(set(options) - {"scenario", "state"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; valid are ['scenario', 'state']")
        source = self._scenario_arg
        if "scenario" in options:
            source = get_scenario(options["scenario"], self.plant_kind)
        scenario = source.sample(self.np_random) if isinstance(source, ScenarioSampler) else source
        try:
            self._start(scenario, options.get("state"))
        except ValueError:
            self.scenario = None  # a failed reset leaves no episode to step
            raise
        self._apply_schedule(0.0)
        if self._kern is not None:
            _, stuck, _, zddot, y, ydot = self._kern.post(*self.state, self._table, 0, self._karnopp, True)
            obs, info = self._observe(stuck, None, (zddot, y, ydot))
        else:
            obs, info = self._observe(stuck=bool(self.plant.stuck(*self.state, self.params)))
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any):
        if type(action) is np.ndarray and action.shape == (1,):  # the common case, without a copy
            a = action.astype(float, copy=False)
        else:
            try:
                a = np.asarray(action, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                a = np.array([np.nan, np.nan])  # reported below
        if a.size != 1 or not math.isfinite(a[0]):
            raise ValueError(
                f"action {action!r} is not allowed; it must be one finite voltage in "
                f"[-{self.u_max:g}, {self.u_max:g}] V (out-of-range values are clipped)"
            )
        if self.scenario is None:
            raise RuntimeError("call reset() before step()")
        if self._terminated:  # never continue silently from a state outside the model's validity
            raise RuntimeError(
                f"the episode terminated ({self._reason}); call reset() before step()"
            )
        u = min(max(float(a[0]), -self.u_max), self.u_max)
        u_prev, self._u = self._u, u
        k1 = self._k + 1
        if self._single is not None and (self._next_change >= self._n_changes or
                                         self.scenario.schedule[self._next_change].t > k1 * self.dt + 1e-9):
            # the ordinary step (no parameter step due) in one compiled call; a step that ends the
            # episode is redone below on the general path (the same functions, so the same numbers)
            ref = self._reference_at(k1)
            code, p, z, zdot, stuck, zddot, y, error, reward, obs = self._single(
                *self.state, u, u_prev, self._table, self.dt, self.substeps, self._karnopp, k1,
                self._n_steps, *ref[0], self._scale, self.u_max, self.weights, self.termination_penalty)
            if code == 0:
                self.state, self._k = (p, z, zdot), k1
                info = self._info(p, z, zdot, 0.0 if stuck else zddot, y, error, ref, stuck, None)
                if self.render_mode == "human":
                    self.render()
                return obs, reward, False, k1 >= self._n_steps, info
        # a step that leaves the model's domain may pass through NaN; it is detected and reported
        # (termination_reason), so numpy's warnings about it are noise
        with np.errstate(all="ignore"):
            post, before = None, self.state
            if self._kern is not None:  # the same model, compiled (pma_gym.model.fast)
                p, z, zdot = self._kern.step(*self.state, u, self._table, 0, self.dt, self.substeps,
                                             self._karnopp)
                self._k += 1
                if self._next_change < self._n_changes:
                    self._apply_schedule(self._k * self.dt)  # info at t shows the parameters acting from t on
                code, stuck, zdot, zddot, y, ydot = self._kern.post(p, z, zdot, self._table, 0, self._karnopp,
                                                                    False)
                self.state = (p, z, zdot)
                reason = fast.REASONS[code]
                post = (zddot, y, ydot)
            else:
                p, z, zdot = self.plant.step(*self.state, u, self.params, self.dt, self.substeps)
                self.state = (float(p), float(z), float(zdot))
                self._k += 1
                self._apply_schedule(self._k * self.dt)  # info at t shows the parameters acting from t on
                reason = self._termination_reason()
                stuck = reason is None and bool(self.plant.stuck(*self.state, self.params))
                if stuck:  # the stick phase holds the load: report the velocity as the model holds it
                    self.state = (self.state[0], self.state[1], 0.0)
            if reason is not None and not all(map(math.isfinite, self.state)):
                # the step diverged (e.g. vacuum under the thesis valve, or past the straight joint):
                # never hand back NaN; each non-finite entry keeps its value from before the step
                self.state = tuple(v if math.isfinite(v) else w
                                   for v, w in zip(self.state, before, strict=True))
                stuck, post, reason = False, None, self._termination_reason() or reason
            obs, info = self._observe(stuck, reason, post)
        terminated = reason is not None
        self._terminated, self._reason = terminated, reason
        reward = step_reward(info["error"], u, u_prev, terminated, self._n_steps - self._k + 1, self._scale,
                             self.u_max, self.weights, self.termination_penalty)
        truncated = not terminated and self._k >= self._n_steps
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), terminated, truncated, info

    # ------------------------------------------------------------------ internals
    def _out_of_range(self, z: float) -> str | None:
        par = self.params
        if not np.isfinite(z):
            return "non_finite_state"
        if z <= par.z_min:
            return "length_below_min"
        if self.plant_kind == "joint" and z >= par.z0:
            return "joint_straight"
        if z >= par.z_upper:
            return "length_above_max"
        return None

    def _termination_reason(self) -> str | None:
        # a finite length past the working range is the cause even when p or zdot blew up with it
        if np.isfinite(self.state[1]) and (reason := self._out_of_range(self.state[1])) is not None:
            return reason
        if not all(np.isfinite(self.state)):
            return "non_finite_state"
        return None

    def output(self, z: float, zdot: float) -> tuple[float, float]:
        """Plant output and its rate: (z, zdot) for the length plant, (alpha, alpha_dot) for the joint."""
        return z, zdot

    def reference(self, t: float) -> tuple[tuple, tuple]:
        """Reference at t in output units and in length units (both with three derivatives)."""
        r = tuple(float(v) for v in self.scenario.reference(t))
        return r, r

    _REF_CHUNK = 256  # control steps of reference evaluated at once (one array call)

    def _to_length(self, r: tuple) -> tuple:
        """A reference in output units mapped to length units (identity for the length plant)."""
        return r

    def _reference_at(self, k: int) -> tuple[tuple, tuple]:
        """``reference(k*dt)``, evaluated on the time grid a chunk at a time and looked up."""
        if k > self._n_steps:
            return self.reference(k * self.dt)
        chunk = k // self._REF_CHUNK
        rows = self._ref_chunks.get(chunk)
        if rows is None:
            k0 = chunk * self._REF_CHUNK
            t = np.arange(k0, min(k0 + self._REF_CHUNK, self._n_steps + 1)) * self.dt
            r = np.broadcast_arrays(*self.scenario.reference(t))
            out = list(map(tuple, np.stack(r, axis=1).tolist()))
            if self.plant_kind == "length":
                rows = list(zip(out, out, strict=True))
            else:
                ln = np.stack(np.broadcast_arrays(*self._to_length(tuple(r))), axis=1).tolist()
                rows = list(zip(out, map(tuple, ln), strict=True))
            self._ref_chunks[chunk] = rows
        return rows[k % self._REF_CHUNK]

    def _observe(self, stuck: bool, reason: str | None = None, post: tuple | None = None):
        """Observation and info at the current state; ``post`` = (zddot, y, ydot) if already known."""
        p, z, zdot = self.state
        ref_out, ref_len = self._reference_at(self._k)
        if post is None:
            finite = reason != "non_finite_state"
            y, ydot = self.output(z, zdot) if reason is None else (z, zdot)
            if reason is not None and self.plant_kind == "joint":
                y, ydot = (float(np.nan_to_num(v)) for v in self.output(min(z, self.params.z0), zdot))
            zddot = float(self.plant.acceleration(p, z, zdot, self.params)) if finite else 0.0
        else:
            zddot, y, ydot = post
        if reason is not None and not math.isfinite(zddot):  # past the range (Fext undefined): no NaN
            zddot = 0.0
        error = float(y - ref_out[0])
        obs = np.array(observation_entries(p, y, ydot, error, *ref_out, self._u, self._scale, self.u_max),
                       dtype=np.float32)
        info = self._info(p, z, zdot, zddot if not stuck else 0.0, y, error if math.isfinite(error) else 0.0,
                          (ref_out, ref_len), stuck, reason)
        return obs, info

    def _info(self, p, z, zdot, zddot, y, error, ref, stuck, reason) -> dict:
        info = {
            "t": self._k * self.dt, "p": p, "z": z, "zdot": zdot, "zddot": zddot,
            "y": y, "error": error, "ref": ref[1], "ref_output": ref[0], "params": dict(self._params_info),
            "stick": stuck, "u": self._u, "friction": self.friction, "scenario": self.scenario.name,
        }
        if self.plant_kind == "joint":
            info["alpha"] = y
        if reason is not None:
            info["termination_reason"] = reason
        return info

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to gym.make")
            return None
        from pma_gym.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.plant_kind, self.render_mode)
        return self._renderer.draw(self)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class JointMixin:
    """Output maps for the joint: alpha from z (4.42), angle references to length (SPEC 1.3)."""

    plant_kind = "joint"

    def output(self, z: float, zdot: float) -> tuple[float, float]:
        return float(joint_angle(z, self.params)), float(joint_angle_rate(z, zdot, self.params))

    def reference(self, t: float) -> tuple[tuple, tuple]:
        r = tuple(float(v) for v in self.scenario.reference(t))
        return r, tuple(float(v) for v in angle_to_length_derivatives(*r, self.params))

    def _to_length(self, r: tuple) -> tuple:
        return angle_to_length_derivatives(*r, self.params)
