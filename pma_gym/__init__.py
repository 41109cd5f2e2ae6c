"""pma_gym: Gymnasium environments and benchmarks for pneumatic muscle actuators."""

from gymnasium.envs.registration import register, registry

from pma_gym.params import PMAParams

__version__ = "0.1.0"

for _id, _entry in (("pma_gym/PMALength-v0", "PMALength"), ("pma_gym/PMAJoint-v0", "PMAJoint")):
    if _id not in registry:
        register(
            id=_id,
            entry_point=f"pma_gym.envs:{_entry}Env",
            vector_entry_point=f"pma_gym.envs.vector:{_entry}VectorEnv",
            disable_env_checker=False,
        )

__all__ = ["PMAParams", "__version__"]
