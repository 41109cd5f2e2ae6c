"""What a controller reads from an env's ``info``, as a batch: the state, the readings, the parameters.

One computation serves both envs: the controllers' voltages are array functions of any batch
shape, so a batched env's ``(N,)`` arrays and a single env's floats (its batch of one, broadcast
as scalars) go through the same code; ``batch`` and ``reference`` read either. The floats are
passed on as floats rather than made ``(1,)`` arrays: each numpy call on a tiny array costs more
than the arithmetic, and the one-plant call (the reproduction's runs) would slow down for the
same numbers.

The parameters are read as the env holds them, ``info["plant_params"]``: the ``PMAParams`` acting
now (single env) or an object whose attributes are the ``(N,)`` parameter arrays (batched env,
``pma_gym.model.fast.par_columns``). Infos without it (made by hand, or by envs that only give
``info["params"]``, the dict of field values) go through ``ParamsReader``'s dict fallback.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.model.muscle import ForceLaw, resolve_force_law
from pma_gym.model.plant import net_force, slip_acceleration
from pma_gym.params import PMAParams
from pma_gym.plants import PlantKind, plant_of_load

#: the info entries an observer-based controller reads: measured pressure [Pa] and output [m or rad]
MEASURED_KEYS = ("p_meas", "y_meas")


def batch(info: dict, key: str) -> Any:
    """``info[key]`` for the batch computation: a float as it is (one plant), else a float array (N,)."""
    v = info[key]
    return v if isinstance(v, float) else np.asarray(v, dtype=float)


def reference(info: dict) -> tuple[Any, Any, Any, Any]:
    """(yd, yd', yd'', yd''') in length units from ``info["ref"]``: a single env's four floats, or
    the four columns of a batched env's (N, 4) array."""
    ref = info["ref"]
    if isinstance(ref, tuple) and len(ref) == 4:
        return ref
    return tuple(np.asarray(ref, dtype=float).T)


def model_acceleration(p: Any, z: Any, zdot: Any, params: PMAParams, load: str | PlantKind = "vertical",
                       force_law: str | ForceLaw = "thesis") -> Any:
    """z'' reconstructed from the slip model (F_net - C*z')/ms (thesis 4.27), m/s^2.

    Unlike the plant's own acceleration it is not zero in stick; docs/model.md 2 shows this lets the loop
    lock in stick with a standing error.
    """
    f_muscle = resolve_force_law(force_law).force(p, z, params)
    f_load = plant_of_load(load).load_force(z, params)
    return slip_acceleration(net_force(f_load, f_muscle, z, params), zdot, params)


class ParamsReader:
    """The plant's current parameters from ``info``: ``info["plant_params"]`` as it is, else a
    ``PMAParams`` made from the dict ``info["params"]`` (rebuilt only when a value changed)."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self._dict: dict | None = None
        self._params: PMAParams | None = None

    def __call__(self, info: dict) -> Any:
        par = info.get("plant_params")
        if par is not None:
            return par
        d = info.get("params")
        if d is None:
            raise ValueError("knowledge='oracle' needs info['plant_params'] or info['params'] "
                             "(the plant's current parameters)")
        if isinstance(d, PMAParams):
            return d
        if self._params is None or not _same_values(d, self._dict):
            values = {k: v for k, v in d.items() if not k.startswith("_")}  # no gymnasium masks
            self._params = PMAParams(**{k: np.array(v, dtype=float) if np.ndim(v) else v
                                        for k, v in values.items()})
            self._dict = dict(d)  # holds the arrays, so identity checks stay valid
        return self._params


def _same_values(new: dict, old: dict | None) -> bool:
    """Whether two parameter dicts hold the same values (floats, or arrays compared elementwise)."""
    if old is None:
        return False
    try:
        return bool(new == old)  # floats, or the very same arrays (identity)
    except ValueError:  # new arrays of several values: compare the parameters (not the masks)
        return new.keys() == old.keys() and all(new[k] is v or np.array_equal(new[k], v)
                                                for k, v in old.items() if not k.startswith("_"))


class VoltagePolicy:
    """The policy protocol from ``voltages(info)`` (the controller's batch computation):
    ``act_batch`` gives ``(N, 1)`` float32 actions, ``act`` is its row 0 for a single env."""

    def voltages(self, info: dict) -> Any:  # pragma: no cover - every controller defines it
        raise NotImplementedError

    def act_batch(self, obs: np.ndarray, info: dict) -> np.ndarray:
        """Actions ``(N, 1)`` float32 for a batched env's ``info`` (arrays of shape (N,))."""
        return np.asarray(self.voltages(info), dtype=np.float32).reshape(-1, 1)

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        """``np.array([U], dtype=np.float32)`` for a single env's ``info``: row 0 of ``act_batch``."""
        return self.act_batch(obs, info)[0]
