"""Optional numba kernels compiled from the model's own functions (no second copy of the physics).

The physics lives once, in ``pma_gym.model`` (valve, muscle, load, friction, plant, antagonist),
as small numpy functions of a ``PMAParams`` over any batch shape. numba compiles *those same
Python functions*, as they are written, for one plant as floats:

* every model function is registered with numba once (``register_jitable``), so compiled code
  calls it by its own name and numba resolves what it calls (other model functions, numpy) as it
  resolves any global; ``jit_model(fn)`` is ``numba.njit`` of ``fn`` itself;
* the few array idioms whose meaning on one plant is not numpy's go through the primitives of
  ``pma_gym.model.ops`` (``where``, ``clip``, ``ones_like``, ``false_like``, ``nan_to_num``, ``power``,
  ``sqrt``, ``arccos``): numpy's functions there, and here numba implementations registered once
  (``numba.extending.overload``): ``a if cond else b`` for ``where``, ``fast_math``'s vectorisable
  ``power``, ``sqrt`` and ``arccos``; ``ops`` is also the rules' array namespace (``scalar_np``);
* ``PMAParams`` is a namedtuple ``ParTuple`` with the same attribute names (the fields of Table
  4.1, the derived a1..a10 and ``z_upper``), built inside the kernel from one column of a float64
  table (``pack_params``).

``make_kernels`` builds the integrator step of a plant from the functions it is given (a load
force, a valve, a force law, the friction test, the integrator) as closures over their compiled
versions; it mirrors ``Plant.step`` with ``rk4_step``/``euler_step`` operation for operation.
Closures are cached on disk under one source hash (``source_hash``, ``jit_closure``); the model
functions themselves are compiled in the process only when a closure is (numba's disk cache keys a
function by its own file and would miss a change in a callee's).

The batch kernels loop over plants with every model function inlined (LLVM's ``alwaysinline``)
and no branch LLVM cannot turn into a select, so that loop runs as SIMD code (4 plants per
instruction with AVX2).

Another array backend supplies the same primitives the same way: for jax.numpy, ``ops``' functions
would send jax arrays to ``jnp.where``, ``jnp.clip``, ``jnp.power``, ... (registered by that
backend's module as this one registers numba's). The model's other numpy calls are ufuncs
(``np.abs``, ``np.sin``, ...), which do not trace under ``jax.jit``: such a backend would move
them into ``ops`` as well, and the model functions would stay as they are.

Without numba (``HAVE_NUMBA`` false) nothing here is used and the envs call ``Plant.step`` on
numpy arrays; the numbers agree to rounding (``fast_math`` vs numpy's transcendental functions).
"""

from __future__ import annotations

import hashlib
import math
import sys
import types
from collections import namedtuple
from collections.abc import Callable
from typing import Any

import numpy as np

from pma_gym import params as _params
from pma_gym.model import antagonist as _antagonist
from pma_gym.model import friction as _friction
from pma_gym.model import integrators as _integrators
from pma_gym.model import load as _load
from pma_gym.model import muscle as _muscle
from pma_gym.model import ops
from pma_gym.model import plant as _plant
from pma_gym.model import valve as _valve
from pma_gym.params import PARAM_NAMES, PMAParams

#: the largest float, what np.nan_to_num maps +inf to
BIG = float(np.finfo(np.float64).max)

try:  # a dependency of pma-gym; without it the envs fall back to numpy
    import numba

    from pma_gym.model import fast_math

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None
    HAVE_NUMBA = False

DERIVED = ("a1", "a2", "a3", "a4", "a5", "a7", "a8", "a9", "a10", "z_upper")
PAR_FIELDS: tuple[str, ...] = tuple(PARAM_NAMES) + DERIVED
N_PAR = len(PAR_FIELDS)
ParTuple = namedtuple("ParTuple", PAR_FIELDS)  # type: ignore[misc]
"""Stand-in for ``PMAParams`` inside compiled code: same attribute names, floats."""

def pack_params(params: PMAParams, out: np.ndarray | None = None) -> np.ndarray:
    """All fields and derived constants of one (scalar) ``params`` as a float64 vector of N_PAR."""
    out = np.empty(N_PAR) if out is None else out
    for j, name in enumerate(PAR_FIELDS):
        out[j] = getattr(params, name)
    return out


def par_columns(table: np.ndarray) -> Any:
    """A ``ParTuple`` of the rows of a ``(N_PAR, N)`` table: a batch ``PMAParams`` stand-in (views)."""
    return ParTuple(*table)


_ROW = {name: j for j, name in enumerate(PAR_FIELDS)}
#: the fields the derived constants (``params.derived_constants``, ``z_upper``) are made of
_DERIVED_FROM = frozenset(("eta", "R", "T", "ps", "c", "chi", "f", "h", "z_max"))


def param_table(base: PMAParams, m: int, changes: dict[str, Any]) -> np.ndarray:
    """A packed ``(N_PAR, m)`` table of ``base`` with ``changes`` (name -> m values), not validated."""
    table = np.repeat(pack_params(base)[:, None], m, axis=1)
    update_columns(table, np.arange(m), changes)
    return table


def update_columns(table: np.ndarray, ix: np.ndarray, changes: dict[str, Any]) -> None:
    """Set the parameters ``changes`` (name -> one value per column) in the columns ``ix`` of a
    packed table and recompute the derived rows there (no validation: the caller's values are
    known to be valid, e.g. drawn from a sampler's validated ranges)."""
    for name, values in changes.items():
        table[_ROW[name], ix] = values
    if changes and _DERIVED_FROM.isdisjoint(changes):
        return  # e.g. masses and friction thresholds: no derived constant depends on them
    sub = par_columns(table[:, ix])
    derived = {**_params.derived_constants(sub), "z_upper": PMAParams.z_upper.fget(sub)}
    for name, values in derived.items():
        table[_ROW[name], ix] = values


_MODEL_MODULES = (_valve, _muscle, _load, _friction, _plant, _antagonist)


def _model_functions() -> set[Callable]:
    """The model's functions (by identity: the antagonistic joint reuses some names)."""
    return {
        obj
        for m in _MODEL_MODULES
        for obj in vars(m).values()
        if isinstance(obj, types.FunctionType) and obj.__module__ == m.__name__
    }


if HAVE_NUMBA:
    from numba import types as nbt
    from numba.extending import overload, register_jitable

    #: how every model function compiles: numpy's error model (x/0 is inf, no exception and no
    #: branch), inlined by LLVM (only a fully inlined loop over plants vectorises)
    _JIT = {"nogil": True, "error_model": "numpy", "forceinline": True}

    def _scalars(*args: Any) -> bool:
        return all(isinstance(a, (nbt.Number, nbt.Boolean)) for a in args)

    # The primitives' meanings for one plant (``pma_gym.model.ops``), registered once: numba
    # calls these wherever compiled code calls ``ops.where`` etc. on floats.

    @overload(ops.where, jit_options=_JIT)
    def _where(cond, a, b):
        if _scalars(cond, a, b):
            return lambda cond, a, b: a if cond else b

    @overload(ops.clip, jit_options=_JIT)
    def _clip(x, lo, hi):
        if _scalars(x, lo, hi):
            return lambda x, lo, hi: min(max(x, lo), hi)  # numpy's order

    @overload(ops.ones_like, jit_options=_JIT)
    def _ones_like(x):
        if _scalars(x):
            return lambda x: 1.0

    @overload(ops.false_like, jit_options=_JIT)
    def _false_like(x):
        if _scalars(x):
            return lambda x: False

    @overload(ops.nan_to_num, jit_options=_JIT)
    def _nan_to_num(x):
        if _scalars(x):
            def nan_to_num(x):
                if x != x:
                    return 0.0
                if x == math.inf:
                    return BIG
                if x == -math.inf:
                    return -BIG
                return x
            return nan_to_num

    @overload(ops.power, jit_options=_JIT)
    def _power(x, a):
        if _scalars(x, a):
            return lambda x, a: fast_math.power(x, a)  # vectorisable, unlike the C library's pow

    @overload(ops.sqrt, jit_options=_JIT)
    def _sqrt(x):
        if _scalars(x):
            return lambda x: fast_math.sqrt(x)

    @overload(ops.arccos, jit_options=_JIT)
    def _arccos(x):
        if _scalars(x):
            return lambda x: fast_math.arccos(x)

    # Every model function callable from compiled code as it is written: numba resolves the names
    # it calls (other model functions, ``ops``, numpy) as it resolves any global.
    for _fn in _model_functions():
        register_jitable(**_JIT)(_fn)

    def source_hash(*fns: Callable) -> str:
        """The one source hash: of the model's files and of the files the functions ``fns`` are
        written in (with their names). numba's disk cache keys a compiled function by its own file
        only, so code it inlines from another file is hashed into its cache key here."""
        h = hashlib.sha1()
        # not the antagonist module: its kernels hash it through ``fns``, and a change there need
        # not recompile the one-muscle kernels (numba's cache follows each function's own file)
        for mod in (_valve, _muscle, _load, _friction, _plant, _integrators, _params, ops, fast_math,
                    sys.modules[__name__]):
            with open(mod.__file__, "rb") as fh:
                h.update(fh.read())
        for fn in fns:
            fn = getattr(fn, "py_func", fn)  # a compiled function: the Python one it is made from
            code = fn.__code__
            h.update(f"{fn.__module__}.{fn.__qualname__}:{code.co_firstlineno}".encode())
            with open(code.co_filename, "rb") as fh:
                h.update(fh.read())
        return h.hexdigest()[:12]

    #: the array namespace of compiled code (``rules.make_rules``'s ``xp``)
    scalar_np = ops

    class _NoAliasCompiler(numba.core.compiler.Compiler):
        """numba's pipeline with the pointer arguments marked ``noalias`` (as numba does for its
        parallel gufuncs): without it LLVM needs a runtime overlap check per pair of arrays, gives
        up past its limit and leaves a loop that writes many arrays scalar."""

        def __init__(self, typingctx, targetctx, library, args, return_type, flags, locals):
            flags.noalias = True
            super().__init__(typingctx, targetctx, library, args, return_type, flags, locals)

    class _KeyedCache(numba.core.caching.FunctionCache):
        """numba's disk cache for a closure, indexed by a key of ours: numba's own index key pickles
        the closure's cells, and a compiled function's pickle carries an id new in every process."""

        def __init__(self, py_func: Callable, key: str) -> None:
            super().__init__(py_func)
            self._key = key

        def _index_key(self, sig, codegen):
            return (sig, codegen.magic_tuple(), (hashlib.sha256(self._py_func.__code__.co_code).hexdigest(),
                                                 self._key))

    def jit_closure(key: str, inline: bool = False, noalias: bool = False, parallel: bool = False
                    ) -> Callable[[Callable], Any]:
        """A decorator compiling a closure over compiled functions (a kernel factory's), cached on
        disk under ``key`` (``source_hash`` of what it inlines, and the configuration).

        ``inline``: LLVM's ``alwaysinline`` (numba's ``forceinline``): LLVM's own cost model leaves
        the larger model functions as calls, and only a fully inlined loop over plants vectorises.
        ``noalias``: the array arguments are promised not to overlap (callers pass distinct arrays).
        """
        def compile_(fn: Callable) -> Any:
            out = numba.njit(nogil=True, error_model="numpy", parallel=parallel, forceinline=inline,
                             pipeline_class=_NoAliasCompiler if noalias else None)(fn)
            out._cache = _KeyedCache(fn, key)
            return out
        return compile_

    _COMPILED: dict[Callable, Any] = {}

    def jit_model(fn: Callable) -> Any:
        """numba's compile of a model function as it is written, for floats (and ``ParTuple``
        parameters); the model functions it calls are compiled as they are too (registered above)."""
        if fn not in _COMPILED:
            _COMPILED[fn] = numba.njit(**_JIT)(fn)
        return _COMPILED[fn]

    @numba.njit(cache=True, nogil=True, error_model="numpy")
    def _par(c, i):  # ParTuple from column i of the (N_PAR, N) parameter table
        return ParTuple(c[0, i], c[1, i], c[2, i], c[3, i], c[4, i], c[5, i], c[6, i], c[7, i], c[8, i],
                        c[9, i], c[10, i], c[11, i], c[12, i], c[13, i], c[14, i], c[15, i], c[16, i],
                        c[17, i], c[18, i], c[19, i], c[20, i], c[21, i], c[22, i], c[23, i], c[24, i],
                        c[25, i], c[26, i], c[27, i], c[28, i])

    _KERNELS: dict[tuple, Any] = {}

    def make_kernels(load_force: Callable, mass_flow: Callable, muscle_force: Callable, integrator: Callable,
                     stuck: Callable = _friction.karnopp_stuck) -> types.SimpleNamespace:
        """The compiled integrator step of the plant made of these model functions: ``step`` (one
        plant) and ``step_batch`` / ``step_batch_parallel`` (N plants, in place).

        ``load_force(z, params)``, ``mass_flow(u, p, params)``, ``muscle_force(p, z, params)`` and the
        stick test ``stuck(zdot, f_net, params)`` are numpy functions (``Plant``'s parts: a plant
        kind's load force, a valve, a force law's force, the friction law); ``integrator`` is
        ``rk4_step`` or ``euler_step``. Parameters come as a ``(N_PAR, N)`` table (``pack_params``
        columns); plant ``i`` uses column ``i``. Compiled once per set of functions (on disk too).
        """
        key = (load_force, mass_flow, muscle_force, integrator, stuck)
        if key not in _KERNELS:
            if integrator not in (_integrators.rk4_step, _integrators.euler_step):
                raise ValueError(f"integrator {integrator!r}: the kernels have rk4_step and euler_step")
            tag = source_hash(load_force, mass_flow, muscle_force, stuck, make_kernels) + integrator.__name__
            _KERNELS[key] = _build_kernels(
                jit_model(load_force), jit_model(mass_flow), jit_model(muscle_force), jit_model(stuck),
                jit_model(_plant.net_force), jit_model(_plant.state_derivative),
                integrator is _integrators.rk4_step, tag)
            _warm_up(_KERNELS[key])
        return _KERNELS[key]

    def _build_kernels(load_force, mass_flow, muscle_force, stuck, net_force, state_derivative, rk4: bool,
                       tag: str) -> types.SimpleNamespace:
        """The kernels as closures over the compiled model functions (``make_kernels``)."""
        inline = jit_closure(tag, inline=True)

        @inline
        def derivative(p, z, zdot, u, par, s):  # Plant.derivative
            f_net = net_force(load_force(z, par), muscle_force(p, z, par), z, par)
            return state_derivative(p, z, zdot, mass_flow(u, p, par), f_net, s, par)

        @inline
        def substep(p, z, zdot, u, par, h, is_karnopp):
            """One substep of Plant.step with rk4_step / euler_step, operation for operation."""
            f_net = net_force(load_force(z, par), muscle_force(p, z, par), z, par)  # the first stage's too
            s = stuck(zdot, f_net, par) if is_karnopp else False  # Plant.stuck
            zdot = 0.0 if s else zdot
            k1 = state_derivative(p, z, zdot, mass_flow(u, p, par), f_net, s, par)  # derivative
            if rk4:
                k2 = derivative(p + 0.5 * h * k1[0], z + 0.5 * h * k1[1], zdot + 0.5 * h * k1[2], u, par, s)
                k3 = derivative(p + 0.5 * h * k2[0], z + 0.5 * h * k2[1], zdot + 0.5 * h * k2[2], u, par, s)
                k4 = derivative(p + h * k3[0], z + h * k3[1], zdot + h * k3[2], u, par, s)
                w = h / 6.0
                p = p + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
                z = z + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
                zdot = zdot + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
                return p, z, zdot
            return p + h * k1[0], z + h * k1[1], zdot + h * k1[2]

        @inline
        def step(p, z, zdot, u, c, i, dt, substeps, is_karnopp):
            """Plant.step of plant ``i``: ``substeps`` substeps of dt/substeps."""
            par = _par(c, i)
            h = dt / substeps
            for _ in range(substeps):
                p, z, zdot = substep(p, z, zdot, u, par, h, is_karnopp)
            return p, z, zdot

        def step_batch(p, z, zdot, u, c, dt, substeps, is_karnopp):
            """Step N plants in place, the substep loop outside the loop over plants: that inner
            loop has no branch LLVM cannot turn into selects, so it runs as SIMD code over plants
            (``prange`` is ``range`` but in the threaded variant, compiled with ``parallel``)."""
            h = dt / substeps
            for _ in range(substeps):
                for i in numba.prange(p.shape[0]):
                    p[i], z[i], zdot[i] = substep(p[i], z[i], zdot[i], u[i], _par(c, i), h, is_karnopp[i])

        return types.SimpleNamespace(
            derivative=derivative, substep=substep, step=step, step_batch=jit_closure(tag)(step_batch),
            step_batch_parallel=jit_closure(tag + "parallel", parallel=True)(step_batch))

    def kernels(load: str, valve: str, integrator: str, force_law: str = "thesis") -> types.SimpleNamespace:
        """``make_kernels`` of the parts named in the registries (``Plant``'s names)."""
        if integrator not in _integrators.INTEGRATORS:
            raise ValueError(f"unknown integrator {integrator!r}; valid names are ['euler', 'rk4']")
        return make_kernels(_load.LOADS[load], _valve.VALVES[valve], _muscle.FORCE_LAWS[force_law].force,
                            _integrators.INTEGRATORS[integrator])

    def _warm_up(k: types.SimpleNamespace) -> None:
        """Compile (or load from the cache) the signatures the envs use, before the first step."""
        c = pack_params(PMAParams())[:, None]
        p, z, v = 2e5, 0.065, 0.0
        k.step(p, z, v, 0.0, c, 0, 1e-3, 1, True)
        a = np.array([p]), np.array([z]), np.array([v])
        flag = np.ones(1, dtype=bool)
        k.step_batch(*a, np.zeros(1), c, 1e-3, 1, flag)

else:  # pragma: no cover

    def jit_model(fn: Callable) -> Any:
        raise ImportError("numba is not installed (a dependency of pma-gym): pip install numba")

    def kernels(load: str, valve: str, integrator: str, force_law: str = "thesis") -> types.SimpleNamespace:
        raise ImportError("numba is not installed (a dependency of pma-gym): pip install numba")
