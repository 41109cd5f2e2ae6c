"""rl-zoo3 runs of the project's hyperparameters.

``train/hyperparams/zoo/ALGO.yml`` is ``train/hyperparams/ALGO.yml`` in the keys rl-zoo3 reads, for
the plain (non-residual) agent; ``python -m train.zoo`` writes it, a test checks it is current. Use:

    python -m rl_zoo3.train --algo ppo --env pma_gym/PMAJoint-v0 --gym-packages pma_gym \\
        --conf-file train/hyperparams/zoo/ppo.yml

The translation:

* ``control_period`` -> ``env_kwargs: {dt, substeps}`` (the agent acts every control period, the
  plant is still integrated at 1 ms), as ``train.wrappers.make_env`` builds the env;
* ``scenario`` (the training ranges) -> the ``TrainingScenarios`` wrapper, which hands the env the
  domain-randomised sampler at every reset (rl-zoo3's ``env_kwargs`` cannot carry the object);
* actions in [-1, 1]: gymnasium's ``RescaleAction`` wrapper;
* ``normalize``, ``noise_type``/``noise_std``, ``n_envs``, ``n_timesteps``, ``policy`` and the
  algorithm's own arguments: the same keys in rl-zoo3.

Not translated: the residual agent (its wrapper needs the nominal controller and a 1 ms inner env,
which rl-zoo3's single ``env_wrapper`` chain could carry, but its evaluation-set and best-model
bookkeeping is ``pma-gym train``'s), the fixed evaluation episodes (``eval_*``: rl-zoo3 evaluates
on fresh random episodes, every ``--eval-freq`` steps) and the checkpoint period (``--save-freq``).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from pma_gym import plants
from pma_gym.validation import steps_per_period
from train.config import ALGOS, HYPERPARAMS, load_hyperparams, split

ZOO = HYPERPARAMS / "zoo"
#: the env ids written for rl-zoo3: the plants whose episodes ``TrainingScenarios`` draws
ENV_IDS = tuple(sorted(plants.PLANTS[name].env_id for name in plants.supporting("one_muscle")))
SIM_DT = 1e-3
DROPPED = ("eval_episodes", "eval_freq", "eval_seed", "checkpoint_freq", "control_period", "scenario",
           "residual", "residual_overrides", "vec_env")


class TrainingScenarios(gym.Wrapper):
    """Resets the env on the training sampler (``pma_gym.scenarios.make_sampler(plant, kwargs)``)
    unless the caller's reset options name a scenario."""

    def __init__(self, env: gym.Env, **scenario: Any) -> None:
        from pma_gym.scenarios import make_sampler

        super().__init__(env)
        self.sampler = make_sampler(env.unwrapped.plant_kind, scenario)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options = dict(options or {})
        options.setdefault("scenario", self.sampler)
        return self.env.reset(seed=seed, options=options)


def to_zoo(algo: str, env_id: str) -> dict[str, Any]:
    """The rl-zoo3 hyperparameters of ``algo`` on ``env_id`` (see the module docstring)."""
    hp = load_hyperparams(algo, env_id)
    pipe, kwargs = split(hp)
    period = float(pipe.get("control_period", 0.01))
    substeps = steps_per_period("control_period", period, SIM_DT)
    zoo = {k: v for k, v in pipe.items() if k not in DROPPED and k != "env_kwargs"}
    zoo["env_kwargs"] = {**(pipe.get("env_kwargs") or {}), "dt": period, "substeps": substeps}
    zoo["env_wrapper"] = [{"train.zoo.TrainingScenarios": dict(pipe.get("scenario") or {})},
                          {"gymnasium.wrappers.RescaleAction": {"min_action": -1.0, "max_action": 1.0}}]
    zoo.update(kwargs)
    return zoo


def write(folder: Path = ZOO) -> list[Path]:
    """Write ``folder/ALGO.yml`` for every algorithm (all env ids in each)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for algo in ALGOS:
        table = {env: to_zoo(algo, env) for env in ENV_IDS}
        path = folder / f"{algo}.yml"
        path.write_text(f"# rl-zoo3 hyperparameters of train/hyperparams/{algo}.yml, written by "
                        "`python -m train.zoo` (see train/zoo.py)\n" + yaml.safe_dump(table, sort_keys=False))
        paths.append(path)
    return paths


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else ZOO):
        print(f"wrote {p}")
