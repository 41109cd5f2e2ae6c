"""The one place that chooses numpy or numba for the envs, and the step both envs call.

A step is the plant's integrator step (``transition``, ``pma_gym.model``) followed by the rules
of ``pma_gym.envs.rules`` (``after_transition``). ``stepper(kind, valve, integrator, backend)``
returns an object with

* ``step(...)``: N plants as arrays, used by the batched env (and by the single env on numpy);
* ``single(...)``: one plant as floats in one compiled call, used by the single env on numba
  (the loop body of ``step``: the same functions, so the same numbers as plant i of a batch).

Both are made from the plant kind's own functions (``kind.load_force``, ``kind.output``, ...), the
force law's and the valve's: ``rules.make_rules`` on numpy (or on floats), and on numba's scalar
stand-in with ``fast.make_kernels`` for the integrator, compiled once per (kind, valve,
integrator, force law). So nothing of the step is written twice, and a plant kind defined
anywhere gets both backends.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from typing import Any

import numpy as np

from pma_gym.envs import rules
from pma_gym.model import fast
from pma_gym.model.friction import karnopp_stuck
from pma_gym.model.integrators import INTEGRATORS
from pma_gym.model.muscle import FORCE_LAWS, ForceLaw, resolve_force_law
from pma_gym.model.plant import Plant, net_force, slip_acceleration
from pma_gym.model.valve import VALVES
from pma_gym.plants import PlantKind, plant_of_load

BACKENDS = ("auto", "numba", "numpy")


def compilable(valve: Any, integrator: Any, force_law: Any = "thesis") -> bool:
    """Whether the numba kernels exist for these parts (registry names; a callable runs on numpy)."""
    return valve in ("thesis", "physical") and integrator in ("rk4", "euler") and \
        _law_name(force_law) in FORCE_LAWS


def _law_name(force_law: Any) -> str | None:
    """The registry name of a force law given by name or as one of the registered objects."""
    law = resolve_force_law(force_law)
    return law.name if FORCE_LAWS.get(law.name) is law else None


def select_backend(backend: str, valve: Any = "thesis", integrator: Any = "rk4",
                   force_law: Any = "thesis") -> str:
    """``"numba"`` or ``"numpy"``: ``"auto"`` takes numba where it is installed and compiles the
    parts, else numpy; an explicit ``"numba"`` that cannot be had is an error saying why."""
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}; valid are {list(BACKENDS)}")
    if backend == "numpy":
        return "numpy"
    if backend == "numba" and not fast.HAVE_NUMBA:
        raise ValueError("backend = 'numba' needs numba (pip install numba); or use 'numpy'")
    if not compilable(valve, integrator, force_law):
        if backend == "numba":
            raise ValueError(
                f"backend = 'numba' compiles the named parts only (valve 'thesis' or 'physical', "
                f"integrator 'rk4' or 'euler', force law {sorted(FORCE_LAWS)}); got valve {valve!r}, "
                f"integrator {integrator!r}, force law {force_law!r}: use backend 'auto' or 'numpy'"
            )
        return "numpy"
    return "numba" if fast.HAVE_NUMBA else "numpy"


def _rule_functions(kind: PlantKind, law: ForceLaw, compile_: Callable[[Callable], Any]) -> dict[str, Any]:
    """The plant's functions the rules take (``rules.make_rules``): the kind's load force and
    output map, the force law's force and lengths, the model's net force, slip acceleration and
    Karnopp stick test, each through ``compile_`` (numba's, or none for numpy)."""
    fns = {
        "load_force": kind.load_force, "muscle_force": law.force, "lengths": law.lengths,
        "output": kind.output, "output_rate": kind.output_rate, "net_force": net_force,
        "slip_acceleration": slip_acceleration, "stick_test": karnopp_stuck,
    }
    return dict({name: compile_(fn) for name, fn in fns.items()}, straightens=kind.straightens)


def _scalar_where(cond: Any, a: Any, b: Any) -> Any:
    return a if cond else b


def _scalar_nan_to_num(x: float) -> float:
    return 0.0 if x != x else max(min(x, fast.BIG), -fast.BIG)


#: numpy for one plant as Python floats (bools as numpy bools, so that ``~`` stays logical not):
#: what numba's scalar stand-in does, for the single env on the numpy backend
_np_floats = types.SimpleNamespace(
    where=_scalar_where, clip=lambda x, lo, hi: min(max(x, lo), hi), minimum=min, abs=abs,
    isfinite=lambda x: np.bool_(math.isfinite(x)), nan_to_num=_scalar_nan_to_num,
)


class _KarnoppWhere:
    """The friction law of a batch: Karnopp for the plants whose flag is set, viscous elsewhere."""

    def __init__(self) -> None:
        self.mask: Any = True

    def __call__(self, zdot: Any, f_net: Any, params: Any) -> Any:
        return karnopp_stuck(zdot, f_net, params) & self.mask


class NumpyStepper:
    """The step on numpy arrays: ``Plant.step`` then the rules, over any batch size."""

    backend = "numpy"

    def __init__(self, kind: PlantKind, valve: Any, integrator: Any, force_law: Any = "thesis") -> None:
        self._friction = _KarnoppWhere()
        self.plant = Plant(load=kind.load_force, valve=valve, friction=self._friction, integrator=integrator,
                           force_law=force_law)
        fns = _rule_functions(kind, self.plant.law, rules.as_written)
        self.rules = rules.make_rules(np, **fns)
        self._float_rules = rules.make_rules(_np_floats, **fns)
        self._float_par: tuple[bytes, Any] = (b"", None)

    def _floats(self, table: np.ndarray) -> Any:
        """Column 0 of a parameter table as a ``ParTuple`` of floats, rebuilt only when it changes."""
        key = table[:, 0].tobytes()
        if self._float_par[0] != key:
            self._float_par = (key, fast.ParTuple(*table[:, 0].tolist()))
        return self._float_par[1]

    def single(self, p, z, zdot, u, u_prev, u_plant, c_step, c_out, dt, substeps, karnopp, at_reset, k,
               n_steps, r0, r1, r2, r3, scale, u_max, weights, penalty) -> tuple:
        """One plant's step as ``NumbaStepper.single``: the integrator on numpy, the rules on floats."""
        self._friction.mask = np.bool_(karnopp)
        with np.errstate(all="ignore"):
            p1, z1, v1 = (float(v) for v in self.plant.step(p, z, zdot, u_plant, self._floats(c_step), dt,
                                                             substeps))
            *out, obs = self._float_rules.after_transition(
                p1, z1, v1, p, z, zdot, self._floats(c_out), np.bool_(karnopp),
                np.bool_(at_reset), k, n_steps, r0, r1, r2, r3, u, u_prev, scale, u_max, weights, penalty)
        code, stuck, p1, z1, v1, acc, y, e, r, te, tr = out
        return (int(code), bool(stuck), float(p1), float(z1), float(v1), float(acc), float(y), float(e),
                float(r), bool(te), bool(tr), np.array(obs, dtype=np.float32))

    def step(self, p, z, zdot, u, u_prev, u_plant, c_step, c_out, karnopp, at_reset, k, n_steps, ref,
             consts: tuple, threads: int = 1) -> tuple:
        """One step of N plants: state, commanded voltage (and the previous one), the voltage that
        acts on the plant (``u_plant``: the command through the valve's dynamics), flags and counts
        as arrays of shape (N,), ``ref`` (4, N) in output units, parameter tables (N_PAR, N)
        (``c_step`` acts during the step, ``c_out`` from its end on), ``consts`` = (dt, substeps,
        output scale, u_max, reward weights, termination penalty). Returns ``after_transition``'s
        tuple with the observation as an (N, 9) float32 array."""
        dt, substeps, scale, u_max, weights, penalty = consts
        self._friction.mask = karnopp
        with np.errstate(all="ignore"):  # a diverging step is caught by the rules (never NaN out)
            p1, z1, v1 = self.plant.step(p, z, zdot, u_plant, fast.par_columns(c_step), dt, substeps)
            out = self.rules.after_transition(
                np.asarray(p1, dtype=float), np.asarray(z1, dtype=float), np.asarray(v1, dtype=float),
                p, z, zdot, fast.par_columns(c_out), karnopp, at_reset, k, n_steps, *ref, u, u_prev,
                scale, u_max, weights, penalty)
            obs = np.stack(np.broadcast_arrays(*out[-1]), axis=-1).astype(np.float32)
        return (*(np.asarray(v) for v in out[:-1]), obs)


def _compiled_step(transition: Any, after_transition: Any, key: str) -> tuple[Any, Any]:
    """``(single, finish)``: one plant's step in one compiled call, and the rules of N plants
    after the batch integrator, as closures over the compiled ``transition`` and rules."""

    @fast.jit_closure(key)
    def single(p, z, zdot, u, u_prev, u_plant, c_step, c_out, dt, substeps, karnopp, at_reset, k, n_steps,
               r0, r1, r2, r3, scale, u_max, weights, penalty):
        """One plant's step in one call: the loop body of ``finish`` after ``transition``."""
        p1, z1, v1 = transition(p, z, zdot, u_plant, c_step, 0, dt, substeps, karnopp)
        code, stuck, p1, z1, v1, acc, y, e, r, te, tr, o = after_transition(
            p1, z1, v1, p, z, zdot, fast._par(c_out, 0), karnopp, at_reset, k, n_steps, r0, r1, r2, r3, u,
            u_prev, scale, u_max, weights, penalty)
        obs = np.empty(9, dtype=np.float32)
        obs[0], obs[1], obs[2], obs[3], obs[4], obs[5], obs[6], obs[7], obs[8] = o
        return code, stuck, p1, z1, v1, acc, y, e, r, te, tr, obs

    @fast.jit_closure(key, noalias=True)
    def finish(p, z, zdot, p0, z0, zdot0, c, karnopp, at_reset, k, n_steps, ref, u, u_prev, scale, u_max,
               weights, penalty, code, stuck, zddot, y, error, reward, terminated, truncated, obs_t):
        """``after_transition`` of N plants into the given arrays (state in place, observation as the
        rows of ``obs_t`` (9, N): contiguous rows vectorise, the (N, 9) layout's stride-9 stores do
        not)."""
        for i in range(p.shape[0]):
            cd, s, pi, zi, vi, acc, yy, e, r, te, tr, o = after_transition(
                p[i], z[i], zdot[i], p0[i], z0[i], zdot0[i], fast._par(c, i), karnopp[i], at_reset[i],
                k[i], n_steps[i], ref[0, i], ref[1, i], ref[2, i], ref[3, i], u[i], u_prev[i], scale, u_max,
                weights, penalty)
            p[i], z[i], zdot[i], code[i], stuck[i], zddot[i], y[i], error[i] = pi, zi, vi, cd, s, acc, yy, e
            reward[i], terminated[i], truncated[i] = r, te, tr
            obs_t[0, i], obs_t[1, i], obs_t[2, i], obs_t[3, i], obs_t[4, i] = o[0], o[1], o[2], o[3], o[4]
            obs_t[5, i], obs_t[6, i], obs_t[7, i], obs_t[8, i] = o[5], o[6], o[7], o[8]

    return single, finish


class NumbaStepper:
    """The step compiled with numba: the model's integrator kernels, then the compiled rules, all
    made from the plant kind's own functions (``fast.make_kernels``, ``rules.make_rules``)."""

    backend = "numba"

    def __init__(self, kind: PlantKind, valve: str, integrator: str, force_law: str = "thesis") -> None:
        law = FORCE_LAWS[force_law]
        kern = fast.make_kernels(kind.load_force, VALVES[valve], law.force, INTEGRATORS[integrator])
        fns = _rule_functions(kind, law, fast.jit_model)
        key = fast.source_hash(rules.make_rules, _compiled_step, kind.load_force, kind.output,
                               kind.output_rate, law.force, law.lengths, VALVES[valve])
        key += f"{integrator}{kind.straightens}"
        self.rules = rules.make_rules(fast.scalar_np, **fns, jit=fast.jit_closure(key, inline=True))
        self.single, self._finish = _compiled_step(kern.step, self.rules.after_transition, key)
        self._batch, self._batch_parallel = kern.step_batch, kern.step_batch_parallel

    def step(self, p, z, zdot, u, u_prev, u_plant, c_step, c_out, karnopp, at_reset, k, n_steps, ref,
             consts: tuple, threads: int = 1) -> tuple:
        """As ``NumpyStepper.step`` (``threads`` > 1: numba's parallel loop for the integrator);
        the state arrays are updated in place too."""
        dt, substeps, scale, u_max, weights, penalty = consts
        n = p.shape[0]
        before = p.copy(), z.copy(), zdot.copy()
        batch = self._batch_parallel if threads > 1 else self._batch
        batch(p, z, zdot, u_plant, c_step, dt, substeps, karnopp)
        code = np.empty(n, dtype=np.int64)
        stuck, terminated, truncated = (np.empty(n, dtype=bool) for _ in range(3))
        zddot, y, error, reward = (np.empty(n) for _ in range(4))
        obs_t = np.empty((9, n), dtype=np.float32)
        self._finish(p, z, zdot, *before, c_out, karnopp, at_reset, k, n_steps, ref, u, u_prev, scale, u_max,
                     weights, penalty, code, stuck, zddot, y, error, reward, terminated, truncated, obs_t)
        return code, stuck, p, z, zdot, zddot, y, error, reward, terminated, truncated, obs_t.T.copy()


_STEPPERS: dict[tuple, Any] = {}


def stepper(kind: PlantKind | str, valve: Any, integrator: Any, backend: str, force_law: Any = "thesis"
            ) -> NumpyStepper | NumbaStepper:
    """The step for a plant kind, valve, integrator and force law on ``backend``
    (``select_backend``'s answer). The kind is a ``PlantKind`` of ``pma_gym.plants`` or one made
    elsewhere: its own functions are what runs and is compiled (once per kind and parts, shared).
    A load model's name (``"vertical"``, ``"joint"``) stands for the kind with that load."""
    kind = plant_of_load(kind) if isinstance(kind, str) else kind
    if backend == "numpy":
        return NumpyStepper(kind, valve, integrator, force_law)
    law = _law_name(force_law)
    key = (kind.load_force, kind.output, kind.output_rate, kind.straightens, valve, integrator, law)
    if key not in _STEPPERS:
        _STEPPERS[key] = NumbaStepper(kind, valve, integrator, law)
    return _STEPPERS[key]
