"""The batched core's parts that do not depend on the backend, for N plants: reset-option and
action checks, the parameters acting now with their schedules, and the common ``info`` entries.

``PMAVectorEnv`` runs them on its N plants; ``PMAEnv`` is the case N = 1 (row 0), with scalar
``info``. So a rule about options, actions, parameter steps or ``info`` is written here once.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from pma_gym.envs.drawn import StepArrays
from pma_gym.model import fast
from pma_gym.params import PARAM_NAMES, PMAParams
from pma_gym.plants import PlantKind

RESET_OPTIONS = ("scenario", "state")
ONE_MUSCLE_STATE = ("p", "z", "zdot")  # the state names ``options['state']`` takes by default
GEOMETRY = [fast.PAR_FIELDS.index("L"), fast.PAR_FIELDS.index("z0")]  # what maps references


def readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def check_seed(seed: Any) -> int | None:
    """``seed`` as an int, or None; anything else (a bool, a float, a negative number) is refused."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} is not allowed; it must be None or an integer >= 0")
    return int(seed)


def spread_seeds(seed: Any, n: int) -> list[int | None]:
    """The seeds of n envs from a batched reset's ``seed``: env i gets ``seed + i`` for an int (as
    gymnasium's vector envs), all None for None, or the entries of a sequence of n."""
    if seed is None or isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        first = check_seed(seed)
        return [None if first is None else first + i for i in range(n)]
    if isinstance(seed, (list, tuple, np.ndarray)):
        seeds = [check_seed(s) for s in seed]
        if len(seeds) != n:
            raise ValueError(f"seed has {len(seeds)} entries; it must be an int, None or num_envs = {n}")
        return seeds
    raise ValueError(f"seed = {seed!r} is not allowed; it must be None, an integer >= 0 or a "
                     f"sequence of {n} of them")


def check_options(options: Any, n: int, batched: bool,
                  state_names: tuple[str, ...] = ONE_MUSCLE_STATE) -> tuple[np.ndarray | None, dict]:
    """Reset ``options`` checked: (``reset_mask`` or None, the options). The batched env also takes
    ``reset_mask``, and its ``scenario`` and ``state`` (``state_names``: the kind's state) come
    back as one entry per plant; the single env's come back as given (its env checks ``state``)."""
    if options is not None and not isinstance(options, dict):
        raise ValueError(f"reset options = {options!r} must be a dict or None")
    options = dict(options or {})
    mask = options.pop("reset_mask", None) if batched else None
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        valid = sorted((*RESET_OPTIONS, "reset_mask")) if batched else list(RESET_OPTIONS)
        raise ValueError(f"unknown reset option(s) {unknown}; valid are {valid}")
    if batched and "scenario" in options:
        options["scenario"] = per_env(options["scenario"], n, "options['scenario']")
    if batched and "state" in options:
        options["state"] = _states(options["state"], n, state_names)
    if mask is not None:
        mask = np.asarray(mask)
        if mask.dtype != np.bool_ or mask.shape != (n,) or not mask.any():
            raise ValueError(
                f"options['reset_mask'] = {mask!r} must be a bool array of shape ({n},) with a True")
    return mask, options


def per_env(value: Any, n: int, name: str) -> list[Any]:
    """``value`` for each of n envs: a list or tuple of n entries, or one value for all."""
    if isinstance(value, (list, tuple)):
        if len(value) != n:
            raise ValueError(f"{name} has {len(value)} entries; it must have num_envs = {n}")
        return list(value)
    return [value] * n


def _states(st: Any, n: int, names: tuple[str, ...] = ONE_MUSCLE_STATE) -> list[tuple]:
    try:
        arr = np.asarray(st, dtype=float)
    except (TypeError, ValueError):
        arr = np.empty(0)
    k = len(names)
    if arr.shape == (k,):
        return [tuple(arr)] * n
    if arr.shape == (n, k):
        return [tuple(row) for row in arr]
    raise ValueError(f"options['state'] = {st!r} must be ({', '.join(names)}) or one per env, "
                     f"shape ({n}, {k})")


def check_actions(actions: Any, n: int, u_max: float, batched: bool = True, size: int = 1) -> np.ndarray:
    """The voltages of ``actions`` for n plants of ``size`` valves, clipped to [-u_max, u_max]:
    shape (n,) for one valve, else (n, size); ValueError naming the non-finite ones, or a wrong
    number of them."""
    try:
        a = np.asarray(actions, dtype=float)
    except (TypeError, ValueError):
        a = np.empty(0)
    span = f"[-{u_max:g}, {u_max:g}] V"
    shape = (n,) if size == 1 else (n, size)
    if not batched:
        if size == 1 and (a.size != 1 or not math.isfinite(a.reshape(-1)[0])):
            raise ValueError(f"action {actions!r} is not allowed; it must be one finite voltage in {span} "
                             "(out-of-range values are clipped)")
        if a.size != size or not np.all(np.isfinite(a)):
            raise ValueError(f"action {actions!r} of shape {np.shape(actions)} is not allowed; it must be "
                             f"{size} finite voltages, shape ({size},), in {span} (out-of-range values are "
                             "clipped)")
        return np.clip(a.reshape(shape), -u_max, u_max)
    count = f"{n} finite voltages" if size == 1 else f"{size} finite voltages per env"
    allowed = f"{count} in {span}, shape ({n}, {size}) (out-of-range values are clipped)"
    if a.size != n * size:
        raise ValueError(f"actions of shape {np.shape(actions)} are not allowed; they must be {allowed}")
    if not np.all(np.isfinite(a)):
        rows = a.reshape(n, size)
        bad = np.flatnonzero(~np.isfinite(rows).all(axis=1))
        values = rows[bad].reshape(-1).tolist()
        raise ValueError(f"actions of envs {bad.tolist()} are not finite ({values}); they must be {allowed}")
    return np.clip(a.reshape(shape), -u_max, u_max)


def one_action(action: Any, u_max: float, size: int = 1) -> Any:
    """``check_actions`` of one plant: a float for one valve, else the (size,) voltages; the
    common case (a float array of one entry) without array calls."""
    if size == 1 and type(action) is np.ndarray and action.shape == (1,):
        u = float(action[0])
        if math.isfinite(u):
            return min(max(u, -u_max), u_max)
    u = check_actions(action, 1, u_max, batched=False, size=size)
    return float(u[0]) if size == 1 else u[0]


class ParamTable:
    """The parameters acting now in N plants, packed (``table``, (N_PAR, N)), and their steps
    over time: per plant a ``ParamSchedule`` with its ``PMAParams`` (a ``Scenario``'s episode)
    or the arrays of a drawn episode (``StepArrays``, no ``PMAParams``).

    At a step time the new values act from that time on: ``advance(t)`` returns the table that
    acted during the step ending at t (the old values where a step is due).
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.table = np.zeros((fast.N_PAR, n))
        self._before = np.zeros((fast.N_PAR, n))  # the parameters of a step at whose end some change
        self.params: list[PMAParams | None] = [None] * n
        self._schedules: list[Any] = [None] * n
        self.steps = StepArrays(n)
        self._next_t = np.full(n, np.inf)  # each plant's next parameter step time
        self._earliest = math.inf  # their minimum: most steps need no array test
        self.version = 0  # bumped whenever a parameter changes
        self.geometry_version = 0  # bumped whenever the joint geometry (L, z0) changes
        self._info: tuple[int, dict, Any] | None = None

    def start(self, i: int, params: PMAParams, schedule: Any) -> None:
        """Plant i starts an episode at ``params`` with a copy of ``schedule`` (a ``ParamSchedule``;
        its position in the steps is per episode)."""
        schedule = copy.copy(schedule)
        self._schedules[i] = schedule
        self.steps.clear(i)
        self._set(i, params)
        self._set_next(np.array([i]), np.array([schedule.next_time]))

    def start_drawn(self, ix: np.ndarray, d: Any, geometry: bool) -> None:
        """Plants ``ix`` start the drawn episodes ``d``, whose t = 0 columns are in ``table``
        (``geometry``: L or z0 changed there)."""
        for i in ix:
            self.params[i], self._schedules[i] = None, None
        self.steps.set(ix, d)
        self._set_next(ix, self.steps.next_time(ix))
        self.changed(geometry)

    def changed(self, geometry: bool) -> None:
        """Note that ``table`` changed (``geometry``: maybe L or z0)."""
        self.version += 1
        self.geometry_version += geometry

    def _set(self, i: int, params: PMAParams) -> None:
        self.params[i] = params
        old = self.table[GEOMETRY, i].copy()
        fast.pack_params(params, self.table[:, i])
        self.changed(not np.array_equal(old, self.table[GEOMETRY, i]))

    def _set_next(self, ix: np.ndarray, t: np.ndarray) -> None:
        self._next_t[ix] = t
        self._earliest = float(self._next_t.min())

    def advance(self, t: Any) -> np.ndarray:
        """Apply the parameter steps due by the plants' times ``t`` (a float for all, or (N,));
        returns the table that acted during the step (1e-9 s grace, as ``ParamSchedule.due``)."""
        if self._earliest > (t if type(t) is float else float(np.max(t))) + 1e-9:
            return self.table
        due = np.flatnonzero(self._next_t <= t + 1e-9)
        t = np.broadcast_to(t, (self.n,))
        self._before[:] = self.table
        drawn = np.array([self._schedules[i] is None for i in due], dtype=bool)
        for i in due[~drawn]:
            schedule = self._schedules[i]
            self._set(int(i), schedule.apply(self.params[i], float(t[i])))
            self._next_t[i] = schedule.next_time
        if drawn.any():
            rows = due[drawn]
            self.steps.apply(self.table, rows, t[rows])
            self._next_t[rows] = self.steps.next_time(rows)
            self.changed(geometry=True)  # a drawn step may change any parameter
        self._set_next(due, self._next_t[due])
        return self._before

    def param_set(self, i: int) -> PMAParams:
        """Plant i's parameters now; a drawn episode's from its column of the table (validated)."""
        if self.params[i] is not None:
            return self.params[i]
        return PMAParams(**{name: float(self.table[j, i]) for j, name in enumerate(PARAM_NAMES)})

    def info(self, ix: Any, true: np.ndarray) -> tuple[dict, Any]:
        """(``info["params"]``: one array per parameter with gymnasium's ``_name`` masks,
        ``info["plant_params"]``: a ``ParTuple`` of read-only (N,) arrays) of the plants ``ix``;
        for all plants (a slice) kept until a parameter changes."""
        if not isinstance(ix, slice):
            cols = self.table[:, ix]
            out = {name: cols[j] for j, name in enumerate(PARAM_NAMES)}
            out.update({"_" + name: true for name in PARAM_NAMES})
            return out, fast.par_columns(readonly(cols))
        if self._info is None or self._info[0] != self.version:
            cols = readonly(self.table.copy())
            params = {name: cols[j] for j, name in enumerate(PARAM_NAMES)}
            params.update({"_" + name: true for name in PARAM_NAMES})
            self._info = (self.version, params, fast.par_columns(cols))
        return dict(self._info[1]), self._info[2]


def step_info(kind: PlantKind, t: Any, p: Any, z: Any, zdot: Any, zddot: Any, y: Any, error: Any, ref: Any,
              ref_output: Any, params: Any, plant_params: Any, stick: Any, u: Any, friction: Any,
              scenario: Any, u_valve: Any = None, readings: tuple | None = None) -> dict[str, Any]:
    """The ``info`` entries of a step (floats for one plant, arrays for a batch); ``u_valve``
    where valve dynamics act, ``readings`` (p_meas, y_meas) where sensors measure."""
    info = {
        "t": t, "p": p, "z": z, "zdot": zdot, "zddot": zddot, "y": y, "error": error,
        "ref": ref, "ref_output": ref_output, "params": params, "plant_params": plant_params,
        "stick": stick, "u": u, "friction": friction, "scenario": scenario,
    }
    info.setdefault(kind.output_key, y)  # "alpha" for the joint; the length plant has "z"
    if u_valve is not None:
        info["u_valve"] = u_valve
    if readings is not None:  # the policy sees the readings; info keeps the true state
        info["p_meas"], info["y_meas"] = readings
    return info
