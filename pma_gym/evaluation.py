"""Evaluating a policy on a scenario: one episode on the 1 ms grid and its metrics row, as the
benchmark, the baseline sweep and the scripts report it."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

import pma_gym  # noqa: F401 - registers the env ids
from pma_gym import metrics
from pma_gym.plants import PLANTS
from pma_gym.rollout import rollout

#: the env step of an evaluation [s]; a policy acting more slowly holds its action
SIM_DT = 1e-3
#: the fixed-window RMS error starts here [s]: defined for every policy, also one that never settles
RMS_FROM = 0.5


def run_one(policy: Any, scenario: Any, seed: int, params: dict | None = None,
            env_kwargs: dict | None = None) -> tuple[dict, Any]:
    """Roll ``policy`` through ``scenario`` on the 1 ms grid; (metrics row, Trajectory).

    ``params``: overrides of Table 4.1 under the scenario's own (the env's ``params``);
    ``env_kwargs``: further env settings (e.g. ``sensors``, ``valve_dynamics`` of a rig)."""
    kw = {**(env_kwargs or {}), **({"params": dict(params)} if params else {})}
    env = gym.make(PLANTS[scenario.plant].env_id, scenario=scenario, dt=SIM_DT, **kw)
    try:
        traj = rollout(env, policy, seed=seed)
    finally:
        env.close()
    row = metrics.summarize(traj, band=PLANTS[scenario.plant].settling_band, hold=0.1)
    row["rms_error_from_0.5s"] = metrics.rms(traj.error[traj.t >= RMS_FROM])
    peaks = [abs(v) for k, v in row.items() if k.startswith("peak_error_")]
    recs = [v for k, v in row.items() if k.startswith("recovery_time_")]
    row["max_peak_error"] = max(peaks) if peaks else math.nan
    row["max_recovery_time"] = (math.nan if any(not np.isfinite(r) for r in recs) else max(recs)) if recs \
        else math.nan
    row["terminated"] = float(row["terminated"])
    return row, traj
