"""Hyperparameters: one YAML file per algorithm, keyed by env id (the rl-zoo3 layout).

Each env entry mixes pipeline keys (``PIPELINE_KEYS``: budget, env construction, normalisation,
evaluation) with keyword arguments of the SB3 algorithm (everything else). ``--hp key=value``
overrides either kind; values are parsed as YAML (``--hp learning_rate=1e-4``,
``--hp policy_kwargs="{net_arch: [64, 64]}"``). ``residual`` holds the settings of the residual
agent and ``residual_overrides`` the hyperparameters that change when ``--residual`` is given.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

from pma_gym import plants
from pma_gym.validation import check_choice

HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"
ALGOS = ("ppo", "sac", "td3", "recurrentppo", "tqc", "crossq")  # train.algos.CLASSES
ENV_IDS = tuple(sorted(plants.ENV_IDS))
#: the env ids whose plant takes residual agents (on its nominal flatness controller)
RESIDUAL_ENV_IDS = tuple(sorted(plants.PLANTS[name].env_id for name in plants.supporting("residual_agents")))
PIPELINE_KEYS = (
    "n_timesteps", "policy", "n_envs", "normalize", "control_period", "env_kwargs", "scenario",
    "residual", "residual_overrides", "eval_episodes", "eval_freq", "eval_seed", "checkpoint_freq",
    "noise_type", "noise_std", "vec_env", "frame_stack", "smooth", "init_from",
)
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")


def _numeric(value: Any) -> Any:
    """YAML 1.1 reads ``3e-4`` as a string; turn such strings (also nested) into floats."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    if isinstance(value, dict):
        return {k: _numeric(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_numeric(v) for v in value]
    return value


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """``["key=value", ...]`` -> dict, values parsed as YAML."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--hp {item!r} is not allowed; write key=value, e.g. learning_rate=1e-4")
        key, raw = item.split("=", 1)
        out[key.strip()] = _numeric(yaml.safe_load(raw))
    return out


def load_hyperparams(
    algo: str, env_id: str, overrides: dict[str, Any] | None = None, residual: bool = False
) -> dict[str, Any]:
    """The resolved hyperparameters of ``algo`` on ``env_id`` (YAML, then residual, then overrides)."""
    check_choice("algo", algo, ALGOS)
    check_choice("env", env_id, ENV_IDS)
    if residual:
        plants.require(plants.plant_of_env_id(env_id), "residual_agents", "residual agents (--residual)")
    text = (HYPERPARAMS / f"{algo}.yml").read_text()
    table = yaml.safe_load(text) or {}
    if env_id not in table:
        raise ValueError(f"train/hyperparams/{algo}.yml has no entry for {env_id!r}; has {list(table)}")
    hp = _numeric(copy.deepcopy(table[env_id]))
    extra = hp.pop("residual_overrides", {}) or {}
    if residual:
        hp.update(extra)
        hp.setdefault("residual", {"scale": 2.0, "nominal": {}})
    else:
        hp.pop("residual", None)
    hp.update(overrides or {})
    if not residual:
        hp.pop("residual", None)
    return hp


def split(hp: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(pipeline settings, SB3 algorithm kwargs)."""
    pipe = {k: v for k, v in hp.items() if k in PIPELINE_KEYS}
    algo = {k: v for k, v in hp.items() if k not in PIPELINE_KEYS}
    return pipe, algo


def build_algo_kwargs(algo_kwargs: dict[str, Any], n_actions: int = 1, pipe: dict | None = None) -> dict:
    """Turn YAML values into SB3 objects: activation names, ``lin_X`` schedules, action noise."""
    import numpy as np
    import torch

    kw = copy.deepcopy(algo_kwargs)
    pk = kw.get("policy_kwargs")
    if isinstance(pk, dict) and isinstance(pk.get("activation_fn"), str):
        check_choice("policy_kwargs.activation_fn", pk["activation_fn"], ACTIVATIONS)
        pk["activation_fn"] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU,
                               "leaky_relu": torch.nn.LeakyReLU}[pk["activation_fn"]]
    for key in ("learning_rate", "clip_range"):
        v = kw.get(key)
        if isinstance(v, str) and v.startswith("lin_"):
            start = float(v[4:])
            kw[key] = lambda progress, s=start: progress * s
    pipe = pipe or {}
    if pipe.get("noise_type"):
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        check_choice("noise_type", pipe["noise_type"], ("normal", "ornstein-uhlenbeck"))
        cls = NormalActionNoise if pipe["noise_type"] == "normal" else OrnsteinUhlenbeckActionNoise
        std = float(pipe.get("noise_std", 0.1))
        kw["action_noise"] = cls(np.zeros(n_actions), std * np.ones(n_actions))
    return kw
