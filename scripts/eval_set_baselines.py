"""Episode reward of the flatness controllers on the agents' held-out evaluation set.

The set is ``pma_gym.scenarios.eval_scenarios`` drawn from the training sampler. The reward is
the residual env's (mean of the 1 ms env rewards over each 10 ms agent step), with a zero
correction on top of the oracle or the nominal (ms = 0.75 kg) flatness controller; it is the
scale of the ``best eval reward`` column of scripts/training_table.py.
Usage: python scripts/eval_set_baselines.py
"""

from __future__ import annotations

import numpy as np

from baselines import FlatnessController
from pma_gym.scenarios import eval_scenarios, make_sampler
from train.config import load_hyperparams, split
from train.residual import ResidualRule
from train.wrappers import ResidualWrapper, make_env


def main() -> None:
    pipe, _ = split(load_hyperparams("sac", "pma_gym/PMAJoint-v0", residual=True))
    scenarios = eval_scenarios(make_sampler("joint", pipe["scenario"]), int(pipe["eval_episodes"]),
                               int(pipe["eval_seed"]))
    for knowledge in ("oracle", "nominal"):
        totals = []
        for sc in scenarios:
            env = make_env("pma_gym/PMAJoint-v0", sc, 0.01, pipe["residual"], pipe["env_kwargs"])
            if knowledge == "oracle":
                env = ResidualWrapper(env.env, FlatnessController("joint", knowledge="oracle"), hold=10,
                                      rule=ResidualRule(scale=1.0))
            env.reset(seed=0)
            total, done = 0.0, False
            while not done:
                _, r, te, tr, _ = env.step(np.zeros(1))
                total, done = total + r, te or tr
            totals.append(total)
        print(f"flatness-{knowledge}: mean episode reward {np.mean(totals):.4g} over {len(totals)} episodes")


if __name__ == "__main__":
    main()
