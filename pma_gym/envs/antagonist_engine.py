"""The batched engine of the antagonistic-joint env: N plants of ``pma_gym.model.antagonist``.

The batch is the implementation: the state, the runs' references and parameters, the step, the
observation, the reward and the termination rule are arrays over N plants; the single env is its
N = 1 view. Each plant follows a ``Run`` of ``pma_gym.antagonist_runs`` (a catalogue run of
``pma_gym.scenarios.antagonist`` or one drawn by its training sampler), starts on its reference
with the pressures of the flat parametrisation (J16), and meets the run's parameter steps at their
times, as ``antagonist_runs.simulate`` does, so that a controller sees the same plant in both.

The plant is the ``"antagonist"`` row of ``pma_gym.plants.PLANTS``; its state layout and action
size come from there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from pma_gym.antagonist_runs import (
    JOINT_FIELDS,
    PARAM_FIELDS,
    REASONS,
    Run,
    batch_friction,
    end_code,
    plant_parameters,
)
from pma_gym.envs.backend import select_backend
from pma_gym.envs.rules import OBS_BOUND, P_CENTRE, P_SPAN
from pma_gym.envs.vector_reference import BatchedReference
from pma_gym.model import antagonist as ant
from pma_gym.model import fast_antagonist
from pma_gym.model.valve import VALVES
from pma_gym.params import PMAParams
from pma_gym.plants import AntagonistKind
from pma_gym.scenarios.antagonist import ANTAGONIST_RUNS, RunSampler, TrainingRuns
from pma_gym.validation import check_choice, check_nonnegative, check_positive

#: the observation entries, in order (scaling in ``PMAAntagonistEnv``'s docstring)
OBS_NAMES = AntagonistKind.obs_names
#: angle [rad] and its first three derivatives' scales: the working range (about 1.5 rad) lands in [-1, 1]
ANGLE_SCALES = (1.5, 5.0, 50.0, 500.0)
SIGMA_RATE_SCALE = 2e6  # Pa/s of p1 + p2: a 1 bar mean-pressure change over 0.3 s peaks near 0.7e6
#: why an episode ended early (``info["termination_reason"]``)
DEFAULT_SCENARIO = "antagonist-step"
RANDOM = "random"
FORCE_LAWS = ("physical",)
_THESIS_LAW_REFUSED = (
    "force_law = 'thesis' is refused: with the thesis force law the antagonistic pair has negative "
    "stiffness (the pull falls as the muscle shortens less steeply than it must), so no pressure pair "
    "holds the joint (docs/model.md 11); use force_law='physical'"
)


def resolve_run(scenario: Any) -> Run | RunSampler:
    """A ``Run``, a catalogue name's ``Run``, a ``RunSampler`` or for ``"random"`` the training
    sampler (``TrainingRuns``); else a ``ValueError`` listing the valid names."""
    if scenario is None:
        scenario = DEFAULT_SCENARIO
    if isinstance(scenario, (Run, RunSampler)):
        return scenario
    if isinstance(scenario, str) and scenario == RANDOM:
        return TrainingRuns()
    if isinstance(scenario, str) and scenario in ANTAGONIST_RUNS:
        return ANTAGONIST_RUNS[scenario]
    raise ValueError(f"scenario = {scenario!r} is not allowed; valid are a pma_gym.antagonist_runs.Run, "
                     f"a pma_gym.scenarios.antagonist.RunSampler, {RANDOM!r} (the training sampler) "
                     f"or one of {list(ANTAGONIST_RUNS)}")


def check_settings(valve: Any, force_law: Any, friction: Any) -> None:
    """The plant options, refused with the reason (the thesis force law) or the valid values."""
    check_choice("valve", valve, tuple(VALVES))
    if force_law == "thesis":
        raise ValueError(_THESIS_LAW_REFUSED)
    check_choice("force_law", force_law, FORCE_LAWS)
    if friction is not None:
        check_choice("friction", friction, ant.JOINT_FRICTIONS + (None,))


def _bound(v: np.ndarray) -> np.ndarray:
    """Into the observation Box; NaN -> 0 (a state that ended non-finite)."""
    return np.clip(np.where(v != v, 0.0, v), -OBS_BOUND, OBS_BOUND)


def _change_times(run: Run) -> list[float]:
    return sorted([w for w, _ in run.steps] + ([run.mass_time] if math.isfinite(run.mass_time) else []))


class AntagonistEngine:
    """N antagonistic joints stepped together; every per-plant quantity is an array over them.

    Args:
        n: number of plants.
        valve, force_law, friction: the plant's options (``friction`` None: each run's own law).
        dt, substeps, u_max: control step [s], RK4 steps per control step, valve range [V].
        params, joint: the muscles' ``PMAParams`` and the pair's ``AntagonistParams`` before each
            run's own settings and steps.
        weights: (w_e, w_c, w_u) of the reward; scales: (s_theta [rad], s_sigma [Pa]).
        termination_penalty: subtracted from the reward of a step that ends the episode early.
        backend: ``"auto"``, ``"numba"`` or ``"numpy"`` for the integrator step, chosen by
            ``select_backend`` (the rest of the step is numpy on both).
    """

    def __init__(self, n: int, valve: str = "physical", force_law: str = "physical",
                 friction: str | None = None, dt: float = 1e-3, substeps: int = 1, u_max: float = 5.0,
                 params: PMAParams | None = None,
                 joint: ant.AntagonistParams | None = None, weights: tuple = (1.0, 0.1, 0.01),
                 scales: tuple = (0.01, 2e4), termination_penalty: float = 100.0,
                 backend: str = "auto") -> None:
        check_settings(valve, force_law, friction)
        self.backend = select_backend(backend, valve, "rk4", force_law)
        self._kernels = fast_antagonist.make_kernels(valve) if self.backend == "numba" else None
        self._tables: tuple[np.ndarray, np.ndarray] | None = None  # the packed parameters (numba)
        self.n, self.valve, self.force_law, self.friction = int(n), valve, force_law, friction
        self.dt, self.substeps = check_positive("dt", dt), check_positive("substeps", substeps, integer=True)
        self.u_max = check_positive("u_max", u_max)
        for name, value in zip(("w_e", "w_c", "w_u"), weights, strict=True):
            check_nonnegative(name, value)
        for name, value in zip(("s_theta", "s_sigma"), scales, strict=True):
            check_positive(name, value)
        self.weights, self.scales = tuple(map(float, weights)), tuple(map(float, scales))
        self.termination_penalty = check_nonnegative("termination_penalty", termination_penalty)
        if params is not None and not isinstance(params, PMAParams):
            raise ValueError(f"params = {params!r} is not allowed; it must be a PMAParams or None")
        if joint is not None and not isinstance(joint, ant.AntagonistParams):
            raise ValueError(f"joint = {joint!r} is not allowed; it must be an AntagonistParams or None")
        self.base_params, self.base_joint = params or PMAParams(), joint or ant.AntagonistParams()
        n = self.n
        self.runs: list[Run | None] = [None] * n
        self.names = np.full(n, None, dtype=object)  # each run's name, for info
        self.theta_ref, self.p_bar_ref = BatchedReference(n), BatchedReference(n)
        self.theta, self.omega, self.p1, self.p2 = (np.zeros(n) for _ in range(4))
        self.u = np.zeros((n, 2))
        self.k = np.zeros(n, dtype=np.int64)
        self.n_steps = np.ones(n, dtype=np.int64)
        self.p0_ref = np.zeros(n)  # the ambient pressure of each run's start: sigma_d = 2 (p0 + p_bar_d)
        self.next_change = np.full(n, math.inf)
        self.params, self.joint, self.law = self.base_params, self.base_joint, "viscous"
        self._cols: tuple[dict, dict] = ({}, {})  # PMAParams and AntagonistParams fields set by some run
        self._mixed = False  # whether the batch mixes friction laws (viscous plants: zero thresholds)
        self.refs = (np.zeros((4, n)), np.zeros((2, n)))  # the references now, as ``references`` gives them

    # ----------------------------------------------------------------- episodes
    def reset(self, ix: np.ndarray, scenarios: Sequence[Any], rngs: Sequence[np.random.Generator],
              states: Sequence[Any] | None = None) -> None:
        """Start new episodes in plants ``ix`` (their resolved scenarios, generators and optional
        start states (theta, omega, p1, p2)); the others keep theirs."""
        base = {"params": self.base_params, "joint": self.base_joint}  # the sampler's feasibility check
        for j, i in enumerate(ix):
            src = resolve_run(scenarios[j])
            run = src if isinstance(src, Run) else src.sample(rngs[j], **base)
            self.runs[i] = run
            self.names[i] = run.name
            self.theta_ref.set(int(i), run.theta)
            self.p_bar_ref.set(int(i), run.p_bar)
        self.k[ix] = 0
        self.u[ix] = 0.0
        self.n_steps[ix] = [int(round(self.runs[i].duration / self.dt)) for i in ix]
        self.next_change[ix] = -math.inf  # their parameters are due now
        self._update_params()
        self.p0_ref[ix] = np.broadcast_to(self.params.p0, (self.n,))[ix]
        th, sg = self.refs = self.references()
        p1, p2 = ant.flat_pressures(th[0], th[1], th[2], sg[0], self.params, self.joint)
        self.theta[ix], self.omega[ix] = th[0][ix], th[1][ix]
        self.p1[ix], self.p2[ix] = np.broadcast_to(p1, (self.n,))[ix], np.broadcast_to(p2, (self.n,))[ix]
        if states is not None:
            for j, i in enumerate(ix):
                if states[j] is not None:
                    self.theta[i], self.omega[i], self.p1[i], self.p2[i] = check_state(states[j])

    def _update_params(self) -> None:
        """The plant parameters acting now, recomputed for the plants whose run has a step due (or
        that were just reset) and scattered into per-field columns over the batch."""
        t = self.k * self.dt
        due = t >= self.next_change - 1e-12
        if not due.any():
            return
        laws = {r.friction for r in self.runs}
        mixed = self.friction is None and len(laws) > 1
        if mixed != self._mixed:  # the zero thresholds of the viscous plants change everywhere
            self._mixed, due = mixed, np.ones(self.n, dtype=bool)
        ix = np.flatnonzero(due)
        sub = plant_parameters([self.runs[i] for i in ix], t[ix], self.base_params, self.base_joint,
                               self.friction, mixed)
        for base, part, cols in zip((self.base_params, self.base_joint), sub, self._cols, strict=True):
            for name in (PARAM_FIELDS if base is self.base_params else JOINT_FIELDS):
                value = getattr(part, name)
                if np.ndim(value) == 0 and name not in cols:
                    continue  # no run has set this field: the base value
                if name not in cols:
                    cols[name] = np.full(self.n, float(getattr(base, name)))
                cols[name][ix] = value
        par, jnt = self._cols
        self.params = self.base_params.with_changes(**par) if par else self.base_params
        self.joint = self.base_joint.with_changes(**jnt) if jnt else self.base_joint
        self.law = batch_friction(self.runs, self.friction)
        if self._kernels is not None:
            self._tables = fast_antagonist.param_tables(self.params, self.joint, self.n)
        for i in ix:
            later = [w for w in _change_times(self.runs[i]) if not t[i] >= w - 1e-12]
            self.next_change[i] = later[0] if later else math.inf

    # ----------------------------------------------------------------- the step
    def references(self) -> tuple[np.ndarray, np.ndarray]:
        """(theta_d, theta_d', theta_d'', theta_d''') as (4, N) and (sigma_d, sigma_d') as (2, N) now."""
        t = self.k * self.dt
        th, pb = self.theta_ref(t), self.p_bar_ref(t)
        return th, np.stack([2.0 * (self.p0_ref + pb[0]), 2.0 * pb[1]])

    def step(self, u: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance the plants ``active`` by one control step under voltages ``u`` (N, 2), already
        clipped; returns (reward, code) of every plant, code 0 or 1 + index into ``REASONS``."""
        new = self._transition(u)
        code = self.outcome(*new)  # judged with the parameters that acted in the step
        for old, x in zip((self.theta, self.omega, self.p1, self.p2), new, strict=True):
            old[active] = np.broadcast_to(x, (self.n,))[active]
        self.u[active] = u[active]
        self.k[active] += 1
        self._update_params()
        th, sg = self.refs = self.references()
        w_e, w_c, w_u = self.weights
        e_th = (self.theta - th[0]) / self.scales[0]
        e_sg = (self.p1 + self.p2 - sg[0]) / self.scales[1]
        cost = w_e * e_th**2 + w_c * e_sg**2 + w_u * np.sum((u / self.u_max) ** 2, axis=1)
        reward = -np.where(code > 0, 0.0, np.nan_to_num(cost)) - self.termination_penalty * (code > 0)
        return np.where(active, reward, 0.0), np.where(active, code, 0)

    def _transition(self, u: np.ndarray) -> tuple[Any, Any, Any, Any]:
        """The state after one control step of every plant (``antagonist.step``, or its kernel)."""
        if self._kernels is None:
            return ant.step(self.theta, self.omega, self.p1, self.p2, u[:, 0], u[:, 1], self.params,
                            self.joint, self.valve, self.law, self.dt, self.substeps)
        new = self.theta.copy(), self.omega.copy(), self.p1.copy(), self.p2.copy()
        self._kernels.step_batch(*new, np.ascontiguousarray(u, dtype=float), *self._tables, self.dt,
                                 self.substeps, self.law == "karnopp")
        return new

    def outcome(self, theta: Any, omega: Any, p1: Any, p2: Any) -> np.ndarray:
        """``antagonist_runs.end_code`` of every plant: 0 inside, else 1 + the index into ``REASONS``."""
        code = end_code(theta, omega, p1, p2, self.params, self.joint)
        return np.broadcast_to(code, (self.n,)).astype(np.int64)

    def truncated(self) -> np.ndarray:
        return self.k >= self.n_steps

    # ----------------------------------------------------------------- observation and info
    def observation(self) -> np.ndarray:
        """(N, 12) float32 observation, scaled as the env's docstring tabulates and bounded."""
        th, sg = self.refs
        cols = [(self.p1 - P_CENTRE) / P_SPAN, (self.p2 - P_CENTRE) / P_SPAN,
                self.theta / ANGLE_SCALES[0], self.omega / ANGLE_SCALES[1],
                *(th[d] / ANGLE_SCALES[d] for d in range(4)),
                (sg[0] / 2.0 - P_CENTRE) / P_SPAN, sg[1] / SIGMA_RATE_SCALE,
                self.u[:, 0] / self.u_max, self.u[:, 1] / self.u_max]
        return _bound(np.stack(cols, axis=1)).astype(np.float32)

    def info(self, code: np.ndarray) -> dict[str, Any]:
        """Arrays over the plants: the state, the references, the plant's angular acceleration
        (zero in stick), the slack flags (N, 2), the reason of an early end (None where none), the
        parameters acting now and each plant's time and scenario name."""
        th, sg = self.refs
        _, _, s1, s2 = ant.tendon_pulls(self.p1, self.p2, self.theta, self.params, self.joint)
        with np.errstate(invalid="ignore", over="ignore"):
            acc = ant.plant_acceleration(self.theta, self.omega, self.p1, self.p2, self.params, self.joint,
                                         self.law)
        reasons = np.full(self.n, None, dtype=object)
        ended = code > 0
        reasons[ended] = [REASONS[c - 1] for c in code[ended]]
        return {
            "t": self.k * self.dt, "theta": self.theta.copy(), "omega": self.omega.copy(),
            "p1": self.p1.copy(), "p2": self.p2.copy(), "theta_dd": np.broadcast_to(acc, (self.n,)).copy(),
            "theta_ref": th.T.copy(), "sigma_ref": sg.T.copy(), "u": self.u.copy(),
            "slack": np.stack([np.broadcast_to(s1, (self.n,)), np.broadcast_to(s2, (self.n,))], axis=1),
            "termination_reason": reasons, "scenario": self.names.copy(),
            "plant_params": (self.params, self.joint),
        }


def check_state(state: Any) -> tuple[float, float, float, float]:
    """A start state (theta [rad], omega [rad/s], p1, p2 [Pa absolute]), finite, pressures > 0."""
    try:
        arr = np.asarray(state, dtype=float)
    except (TypeError, ValueError):
        arr = np.empty(0)
    if arr.shape != (4,) or not np.all(np.isfinite(arr)) or not (arr[2] > 0 and arr[3] > 0):
        raise ValueError(f"options['state'] = {state!r} is not allowed; it must be (theta, omega, p1, p2): "
                         "four finite numbers with both pressures > 0 Pa")
    return tuple(float(x) for x in arr)  # type: ignore[return-value]
