"""The episode state of N plants, as the batched core holds it: one row per plant.

A row starts from an ``Episode`` (a ``Scenario``'s start, ``start_episode``) or from a sampler's
drawn arrays; it holds the scenario, the parameters acting now and their schedule, the friction
law, the names ``info`` reports, the reference, the step state and the episode's length. The
rows also make the rig's calls (valve voltage, readings, drawn figures) with the rows' generators.

``PMAVectorEnv`` holds N rows; ``PMAEnv`` is the case N = 1 (row 0). So the bookkeeping of an
episode's start and the reference evaluation are written here once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.envs.drawn import start_state
from pma_gym.envs.engine import GEOMETRY, ParamTable, readonly
from pma_gym.envs.episode import EnvSettings, Episode
from pma_gym.envs.sensing import Rig
from pma_gym.envs.vector_reference import BatchedReference
from pma_gym.model import fast


class Rows:
    """N plants' episodes: scenario, parameters (``par``, a ``ParamTable``), friction, reference
    (``ref``, a ``BatchedReference``), state (``p``, ``z``, ``zdot``), last voltage ``u``, step
    ``k`` and length ``n_steps`` per row; the ``rig`` and a generator per row (``rngs``)."""

    def __init__(self, settings: EnvSettings, n: int, rig: Rig) -> None:
        self.settings, self.kind, self.n, self.rig = settings, settings.kind, n, rig
        self.par = ParamTable(n)  # the parameters acting now and their steps
        self.table = self.par.table  # the same array, never replaced
        self.cols = fast.par_columns(self.table)
        self.scenarios: list[Any] = [None] * n  # a Scenario, or (draws, row) of a drawn episode
        self.is_karnopp = np.ones(n, dtype=bool)
        self.friction_names = np.full(n, None, dtype=object)
        self.scenario_names = np.full(n, None, dtype=object)
        self._names_info: tuple[np.ndarray, np.ndarray] | None = None  # read-only copies for info
        self.ref = BatchedReference(n)
        self._ref_len = np.zeros((4, n))
        self._ref_len_version: tuple = (-1, -1)
        self.p, self.z, self.zdot = np.zeros(n), np.full(n, 0.065), np.zeros(n)
        self.u = np.zeros(n)
        self.k = np.zeros(n, dtype=np.int64)
        self.n_steps = np.ones(n, dtype=np.int64)
        self.rngs: list[np.random.Generator | None] = [None] * n
        self._plant_model, self._base_column = settings.plant_model, fast.pack_params(settings.base_params)
        self._scale, self._u_max = self.kind.output_scale, settings.u_max

    # ------------------------------------------------------------------ episode starts
    def start(self, i: int, ep: Episode) -> None:
        """Row i starts the episode ``ep`` (``start_episode``'s)."""
        self.scenarios[i] = ep.scenario
        self.par.start(i, ep.params, ep.schedule)
        self._set_names([i], ep.friction, ep.scenario.name)
        self.ref.set(i, ep.scenario.reference)
        self.p[i], self.z[i], self.zdot[i] = ep.state
        self._restart([i], ep.n_steps)

    def start_drawn(self, ix: np.ndarray, d: Any) -> None:
        """Rows ``ix`` start the episodes a sampler drew as arrays (``d``, one row per entry of ``ix``)."""
        old_geometry = self.table[GEOMETRY][:, ix]
        n_steps, p = start_state(self.settings, self._plant_model, self._base_column, self.table, ix, d)
        self.par.start_drawn(ix, d, not np.array_equal(old_geometry, self.table[GEOMETRY][:, ix]))
        for k, i in enumerate(ix):
            self.scenarios[i] = (d, k)
        self._set_names(ix, self.settings.friction or "karnopp", d.name)
        self.ref.set_terms(ix, d.reference)
        self.p[ix], self.z[ix], self.zdot[ix] = p, d.z_init, 0.0
        self._restart(ix, n_steps)

    def _set_names(self, ix: Any, friction: str, scenario: str) -> None:
        self.is_karnopp[ix] = friction == "karnopp"
        self.friction_names[ix] = friction
        self.scenario_names[ix] = scenario
        self._names_info = None

    def _restart(self, ix: Any, n_steps: Any) -> None:
        self.u[ix] = 0.0
        self.k[ix] = 0
        self.n_steps[ix] = n_steps

    def scenario(self, i: int) -> Any:
        """Row i's scenario; a drawn episode becomes a ``Scenario`` object when first asked for."""
        if isinstance(self.scenarios[i], tuple):
            draws, k = self.scenarios[i]
            self.scenarios[i] = draws.scenario(k)
        return self.scenarios[i]

    def names(self, ix: Any) -> tuple[np.ndarray, np.ndarray]:
        """``info["friction"]`` and ``info["scenario"]`` of the rows ``ix``: for all rows (a slice)
        read-only copies kept until a start changes them (copying object arrays costs more than
        the rest of ``info``)."""
        if not isinstance(ix, slice):
            return self.friction_names[ix], self.scenario_names[ix]
        if self._names_info is None:
            names = (self.friction_names, self.scenario_names)
            self._names_info = tuple(readonly(a.copy()) for a in names)
        return self._names_info

    # ------------------------------------------------------------------ references
    def references(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference of every row at its time, in output and in length units, each (4, N)."""
        ref_out = self.ref(t)
        if self.kind.output_is_length:
            return ref_out, ref_out
        if self._ref_len_version != (self.ref.version, self.par.geometry_version):
            self._ref_len = np.stack(self.kind.reference_to_length(*ref_out, self.cols))  # static rows
            self._ref_len_version = (self.ref.version, self.par.geometry_version)
            return ref_out, self._ref_len.copy()
        ref_len = self._ref_len.copy()
        dyn = self.ref.dynamic
        if dyn.size == self.n:
            ref_len[:] = self.kind.reference_to_length(*ref_out, self.cols)
        elif dyn.size:
            geom = fast.par_columns(self.table[:, dyn])
            ref_len[:, dyn] = self.kind.reference_to_length(*ref_out[:, dyn], geom)
        return ref_out, ref_len

    def references_of(self, ix: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """As ``references`` for the rows ``ix`` alone, at their times ``t`` (N,)."""
        ref_out = self.ref(t, ix)
        return ref_out, self.lengths_of(ix, ref_out)

    def lengths_of(self, ix: np.ndarray, ref_out: np.ndarray) -> np.ndarray:
        """The rows ``ix``'s reference ``ref_out`` (4, len(ix)) in length units."""
        if self.kind.output_is_length:
            return ref_out
        return np.stack(self.kind.reference_to_length(*ref_out, fast.par_columns(self.table[:, ix])))

    CHUNK = 256  # control steps of row 0's reference evaluated at once (one array call)

    def reference_chunk(self, k: int, dt: float) -> tuple[int, int, list[tuple[tuple, tuple]]]:
        """Row 0's reference on the steps [lo, hi) of its time grid (times step*dt) around step k:
        (lo, hi, per step its values in output and in length units as tuples of floats), from
        ``BatchedReference.grid``; a chunk of ``CHUNK`` steps, one step past the episode's end."""
        n_steps = int(self.n_steps[0])
        lo = k if k > n_steps else k - k % self.CHUNK
        hi = k + 1 if k > n_steps else min(lo + self.CHUNK, n_steps + 1)
        ref_out = self.ref.grid(0, np.arange(lo, hi) * dt)
        out = list(map(tuple, ref_out.T.tolist()))
        if self.kind.output_is_length:
            return lo, hi, list(zip(out, out, strict=True))
        ln = self.kind.reference_to_length(*ref_out, fast.par_columns(self.table[:, :1]))
        ln = np.stack(np.broadcast_arrays(*ln), axis=1).tolist()
        return lo, hi, list(zip(out, map(tuple, ln), strict=True))

    # ------------------------------------------------------------------ the rig
    def reset_rig(self, mask: Any = None) -> None:
        """The rig of the rows reset (``mask``; all when None) starts anew, drawn from their generators."""
        self.rig.reset(self.n, mask, self.rngs)

    def _rng(self, ix: Any = None) -> Any:
        """The generators of the rows ``ix`` (all when None); one plant's alone (the same draws)."""
        if self.n == 1:
            return self.rngs[0]
        return self.rngs if ix is None else [self.rngs[i] for i in ix]

    def observe(self, p: np.ndarray, y: np.ndarray, ref: np.ndarray, u: np.ndarray,
                fresh: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(observation, p_meas, y_meas) of all rows after a step (``Rig.observe``)."""
        return self.rig.observe(p, y, ref, u, self._rng(), self._scale, self._u_max, fresh=fresh)

    def observe_reset(self, ix: np.ndarray, p: np.ndarray, y: np.ndarray, ref: np.ndarray,
                      u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(observation, p_meas, y_meas) of the rows ``ix`` just reset (``Rig.observe_reset``)."""
        return self.rig.observe_reset(self.n, ix, p, y, ref, u, self._rng(ix), self._scale, self._u_max)
