"""Gymnasium environments around the one plant model in ``pma_gym.model``."""

from pma_gym.envs.base import OBS_NAMES, PMAEnv
from pma_gym.envs.joint import PMAJointEnv
from pma_gym.envs.length import PMALengthEnv

__all__ = ["OBS_NAMES", "PMAEnv", "PMAJointEnv", "PMALengthEnv"]
