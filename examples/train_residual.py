"""Train a small residual PPO agent on top of the nominal flatness controller, then benchmark it.

    python examples/train_residual.py --quick --out out/examples     # about a thousand steps
    python examples/train_residual.py --out out/examples             # 200k steps (minutes)

The agent folder it writes (``OUT/agent``) is what ``pma-gym benchmark --agent`` takes. The
committed agents of the same kind are in results/residual-agent/ (1M steps each).
"""

from __future__ import annotations

import torch
from _common import parse_args

from pma_gym.apps.cli import main as pma_gym
from train.train import run_training

# small and quick: the default hyperparameters of train/hyperparams/ppo.yml with fewer plants and
# evaluations; the residual rule (the default blend toward a faster controller) stays as it is
QUICK = {"n_envs": 2, "n_steps": 256, "batch_size": 64, "n_epochs": 1, "eval_freq": 512,
         "eval_episodes": 1, "checkpoint_freq": 100000}
FULL = {"eval_freq": 50000, "eval_episodes": 4, "checkpoint_freq": 100000}


def main() -> None:
    args = parse_args(__doc__)
    torch.set_num_threads(1)  # small networks: one thread is the fastest on a shared machine
    agent = run_training("ppo", "pma_gym/PMAJoint-v0", args.out / "agent", residual=True, seed=0,
                         timesteps=1024 if args.quick else 200_000,
                         overrides=QUICK if args.quick else FULL, progress_bar=False)
    print(f"trained {agent}")
    # against the nominal flatness controller it corrects, on thesis-6 and a model-mismatch scenario,
    # one seed: `pma-gym benchmark` prints its report and writes it to OUT/benchmark/benchmark.md
    pma_gym(["benchmark", "--agent", str(agent), "--baselines", "flatness-nominal", "--quick",
             "--no-plots", "--no-progress", "--out", str(args.out / "benchmark")])


if __name__ == "__main__":
    main()
