"""``pma-gym benchmark`` on the antagonistic joint: its named runs under its flatness controllers,
its PID and agents trained on it, scored on the 1 ms grid like the one-muscle runs.

A run's row holds the benchmark's columns: ``rms_error_from_0.5s`` is the angle's RMS error
[rad], ``rms_u`` and ``total_variation_u`` are over both valves, ``terminated`` as for one
muscle; ``rms_sigma_error`` is the pressure sum's RMS error [Pa] over the same window. Columns
that need a one-muscle trajectory (onset, parameter-step peaks) are NaN here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pma_gym import metrics
from pma_gym.evaluation import RMS_FROM, SIM_DT
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS

KIND = PLANTS["antagonist"]
#: the baselines of this plant (``--baselines`` names), built fresh for every run
BASELINES = ("flatness-oracle", "flatness-nominal", "pid")
ANGLE_UNIT = "rad"  # of rms_error_from_0.5s here
#: the one-muscle columns a run here leaves NaN
NAN_COLUMNS = ("rms_error_after_onset", "max_peak_error", "max_recovery_time", "onset_time", "stick_fraction")


def scenarios() -> dict[str, Any]:
    """The plant's named runs (``pma_gym.scenarios.antagonist``)."""
    return KIND.scenarios()


def baseline(name: str) -> Any:
    """The controller called ``name`` (``BASELINES``): the MIMO flatness controller with the plant's
    parameters (oracle) or the nominal ones, or the MIMO PID; else a ValueError naming them."""
    from baselines.antagonist import AntagonistFlatness
    from baselines.antagonist_pid import AntagonistPID

    makers = {"flatness-oracle": AntagonistFlatness, "pid": AntagonistPID,
              "flatness-nominal": lambda: AntagonistFlatness(knowledge="nominal")}
    if name not in makers:
        raise ValueError(f"baseline {name!r} does not apply to the {KIND.name!r} plant; its baselines are "
                         f"{list(BASELINES)}")
    return makers[name]()


def run_one(policy: Any, run: Any, seed: int, params: dict | None = None) -> dict:
    """Roll ``policy`` (a controller of ``baseline`` or an agent with ``reset`` / ``act``) through
    the run on the 1 ms grid; its metrics row (module docstring)."""
    kw = {"params": PMAParams().with_changes(**params)} if params else {}
    env = KIND.env_class()(scenario=run, dt=SIM_DT, **kw)
    obs, info = env.reset(seed=seed)
    agent = hasattr(policy, "act")
    if agent:
        policy.reset(env)
    elif hasattr(policy, "reset"):
        policy.reset()
    t, e_theta, e_sigma, volts = [], [], [], []
    terminated = truncated = False
    while not (terminated or truncated):
        if agent:
            u = np.asarray(policy.act(obs, info), dtype=float).reshape(KIND.action_size)
        else:
            state = (info["theta"], info["omega"], info["p1"], info["p2"])
            u = np.array(policy(state, info["theta_dd"], tuple(info["theta_ref"]), tuple(info["sigma_ref"]),
                                *info["plant_params"]), dtype=float).reshape(KIND.action_size)
        obs, _, terminated, truncated, info = env.step(u)
        t.append(info["t"])
        e_theta.append(info["theta"] - info["theta_ref"][0])
        e_sigma.append(info["p1"] + info["p2"] - info["sigma_ref"][0])
        volts.append(info["u"])
    env.close()
    late, volts = np.array(t) >= RMS_FROM, np.array(volts)
    row: dict[str, Any] = {
        "rms_error_from_0.5s": metrics.rms(np.array(e_theta)[late]),
        "rms_sigma_error": metrics.rms(np.array(e_sigma)[late]),
        "rms_u": metrics.rms(volts), "terminated": float(terminated),
        "total_variation_u": metrics.total_variation(volts[:, 0]) + metrics.total_variation(volts[:, 1]),
    }
    row.update({k: math.nan for k in NAN_COLUMNS})
    return row
