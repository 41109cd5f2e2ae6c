"""Fine-tuning: a training that starts from a trained agent folder (hyperparameter ``init_from``)."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.vec_env import VecNormalize

from train.agent import agent_files, load_config, load_model


def warm_start(model: Any, vnorm: Any, folder: str | None) -> None:
    """Start ``model`` (and its ``VecNormalize`` ``vnorm``) from the trained agent in ``folder``
    (hyperparameter ``init_from``): its policy weights and normalisation statistics, so that a plain
    agent can be fine-tuned under a smooth action whose actions mean what its own did (``slew``,
    ``lowpass``: the action is the target voltage). Nothing is unpickled (``train.agent``)."""
    if not folder:
        return
    cfg = load_config(folder)
    path, stats = agent_files(folder)
    trained = load_model(path, cfg["algo"], cfg)
    if type(trained) is not type(model):
        raise ValueError(f"init_from = {folder!r} holds a {cfg['algo']} agent; this training is "
                         f"{type(model).__name__}")
    if trained.observation_space.shape != model.observation_space.shape:
        raise ValueError(f"init_from = {folder!r}: its agent takes observations of shape "
                         f"{trained.observation_space.shape}, this one {model.observation_space.shape}")
    model.policy.load_state_dict(trained.policy.state_dict())
    if isinstance(vnorm, VecNormalize) and stats is not None:
        obs, ret = vnorm.obs_rms, vnorm.ret_rms
        obs.mean, obs.var, obs.count = stats.obs_mean.copy(), stats.obs_var.copy(), stats.obs_count
        ret.mean, ret.var, ret.count = stats.ret_mean, stats.ret_var, stats.ret_count
