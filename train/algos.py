"""The algorithm classes by name: Stable-Baselines3's and sb3-contrib's (imported on use).

``recurrentppo`` (an LSTM policy: memory to infer the parameters the observation does not show),
``tqc`` and ``crossq`` come from sb3-contrib (the ``train`` extra).
"""

from __future__ import annotations

import importlib

#: name -> (module, class)
CLASSES = {
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "recurrentppo": ("sb3_contrib", "RecurrentPPO"),
    "tqc": ("sb3_contrib", "TQC"),
    "crossq": ("sb3_contrib", "CrossQ"),
}
RECURRENT = ("recurrentppo",)
#: the algorithms with a replay buffer
OFF_POLICY = ("sac", "td3", "tqc", "crossq")


def stacks_before_normalising(algo: str, frame_stack: int) -> bool:
    """Whether a frame stack of ``frame_stack`` observations goes under VecNormalize (the stacked
    observation normalised) rather than over it (normalised observations stacked).

    Under it for the off-policy algorithms: their replay buffer stores the un-normalised
    observation of the VecNormalize it finds, which must then be the stacked one. Training, the
    saved agent and its tests all take the order from here.
    """
    return frame_stack > 1 and algo in OFF_POLICY


def algo_class(name: str) -> type:
    """The SB3 class of ``name``; an unknown name raises, listing the valid ones."""
    if name not in CLASSES:
        raise ValueError(f"algo = {name!r} is not allowed; valid values are {list(CLASSES)}")
    module, cls = CLASSES[name]
    try:
        return getattr(importlib.import_module(module), cls)
    except ImportError as exc:
        raise ModuleNotFoundError(f"algo {name!r} needs {module} ({exc}): "
                                  "pip install 'pma-gym[train]'") from None
