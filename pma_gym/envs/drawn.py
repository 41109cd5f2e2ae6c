"""Episodes a sampler drew as arrays (``EpisodeDraws``), started and run by the batched env
without a ``Scenario`` or ``PMAParams`` object per episode: their start state and their
parameter steps. The sampler checked its ranges once when it was made; what is checked here
is what depends on the env's own settings (its parameters, dt and force law), as arrays."""

from __future__ import annotations

from typing import Any

import numpy as np

from pma_gym.envs.episode import EnvSettings, check_episode
from pma_gym.model import fast
from pma_gym.model.plant import Plant


def start_state(settings: EnvSettings, plant: Plant, base: np.ndarray, table: np.ndarray, ix: np.ndarray,
                d: Any) -> tuple[int, np.ndarray]:
    """Write the drawn episodes ``d``'s parameters at t = 0 into the columns ``ix`` of the
    packed ``table`` (``base``: the env's parameters, packed; with the draw's changes); returns
    the episodes' length in steps and their pressures at rest at ``d.z_init`` (thesis 4.48 for
    ``plant``, ``settings.plant_model``), checked."""
    n_steps = check_episode(settings, d.name, d.duration, "thesis", dict.fromkeys(d.params, "drawn values"))
    table[:, ix] = base[:, None]
    fast.update_columns(table, ix, d.params)
    par = fast.par_columns(table[:, ix])
    z = d.z_init
    lo, hi = (np.broadcast_to(v, z.shape) for v in settings.law.lengths(par))
    hi = settings.kind.top_length(hi, par)
    with np.errstate(all="ignore"):
        p = plant.equilibrium_pressure(z, par)
    bad = np.flatnonzero(~((lo < z) & (z < hi) & np.isfinite(p) & (p > 0)))
    if bad.size:
        k = int(bad[0])
        raise ValueError(
            f"scenario {d.name!r} drew z_init = {float(z[k])!r} m, which with the env's params lies outside "
            f"the working range ({float(lo[k]):g}, {float(hi[k]):g}) m or has no positive equilibrium "
            f"pressure (eq. 4.48 gives {float(p[k])!r} Pa); narrow the sampler's ranges"
        )
    return n_steps, p


class StepArrays:
    """The parameter steps of the drawn episodes of N envs: per env the step times (inf where
    none), the table row each sets and its value, and the index of the next step."""

    def __init__(self, n: int) -> None:
        self.t = np.full((n, 0), np.inf)
        self.row = np.zeros((n, 0), dtype=np.int64)
        self.value = np.zeros((n, 0))
        self.next = np.zeros(n, dtype=np.int64)

    def clear(self, i: int) -> None:
        """Env i runs a ``Scenario`` (its ``ParamSchedule``): no array steps."""
        self.t[i] = np.inf

    def set(self, ix: np.ndarray, d: Any) -> None:
        """Envs ``ix`` take the steps of the drawn episodes ``d``."""
        width = d.step_t.shape[1]
        if width > self.t.shape[1]:
            grow = ((0, 0), (0, width - self.t.shape[1]))
            self.t = np.pad(self.t, grow, constant_values=np.inf)
            self.row, self.value = np.pad(self.row, grow), np.pad(self.value, grow)
        self.t[ix] = np.inf
        self.t[ix, :width] = d.step_t
        rows = np.array([fast.PAR_FIELDS.index(name) for name in d.step_param], dtype=np.int64)
        self.row[ix, :width] = rows[d.step_which]
        self.value[ix, :width] = d.step_value
        self.next[ix] = 0

    def next_time(self, rows: np.ndarray) -> np.ndarray:
        """Time of each env's next step not yet applied (inf when none is left)."""
        k, width = self.next[rows], self.t.shape[1]
        if not width:
            return np.full(len(rows), np.inf)
        return np.where(k < width, self.t[rows, np.minimum(k, width - 1)], np.inf)

    def apply(self, table: np.ndarray, rows: np.ndarray, t: np.ndarray) -> None:
        """Set in ``table`` every step of envs ``rows`` due by their times ``t`` (1e-9 s grace,
        as ``ParamSchedule.due``); the new values act from then on."""
        due, t_due = rows, t
        while due.size:
            go = self.next_time(due) <= t_due + 1e-9
            due, t_due = due[go], t_due[go]
            k = self.next[due]
            table[self.row[due, k], due] = self.value[due, k]
            self.next[due] += 1
            fast.update_columns(table, due, {})
