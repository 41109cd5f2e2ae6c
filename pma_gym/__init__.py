"""pma_gym: Gymnasium environments and benchmarks for pneumatic muscle actuators."""

from gymnasium.envs.registration import register, registry

from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS

__version__ = "0.1.0"

for _kind in PLANTS.values():
    if _kind.env_id not in registry:
        register(id=_kind.env_id, entry_point=_kind.entry_point, vector_entry_point=_kind.vector_entry_point,
                 disable_env_checker=False)

__all__ = ["PMAParams", "__version__"]
