"""Reset speed of the SB3 batched env: how much the episodes' resets cost, measured in one run.

    python benchmarks/reset_speed.py            # env rows and PPO rows, about 2-3 minutes
    python benchmarks/reset_speed.py --no-ppo   # env rows only, about 20 s

Rows (``make_sb3_vec_env``, ``--envs`` plants, a ``--control-period`` agent step):
1. random voltages on the ``random`` training scenario: episodes end after a few agent steps
   (the plant leaves its working range), so this is mostly resets;
2. zero voltage on a fixed scenario (``--fixed``): episodes run their full duration (9 s, 900
   agent steps), so almost no resets: the step alone (the rate the resets are compared with);
3. random voltages on ``--thesis`` (a fixed scenario whose episodes end): fixed-scenario resets;
4. the ratio of row 1 to row 2;
5. (unless ``--no-ppo``) SB3 PPO timesteps/s on ``random`` and on the fixed scenario, and their ratio.

Each env figure is the best of ``--repeats`` timed runs of ``--seconds``, the rows' runs
alternated (other processes share the CPU, so a change of load hits every row; the load average
is printed). The PPO rows run in the order random, fixed, fixed, random (``--ppo-rounds`` times),
each the mean of its runs, so a steady drift of the load cancels. Rates are wall-clock, single
process.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numpy as np
from throughput import ppo_rate  # benchmarks/throughput.py: the same PPO timing

import pma_gym  # noqa: F401  (registers the ids)
from pma_gym.envs.sb3 import make_sb3_vec_env


def _progress(msg: str) -> None:
    print(f"... {msg}", file=sys.stderr, flush=True)


class EnvRun:
    """One timed row: the SB3 batched env on ``scenario`` under ``voltage`` (``"random"``: actions
    uniform in [-1, 1], i.e. +-u_max; ``"zero"``), its best rate kept over the timed runs."""

    def __init__(self, env_id: str, n: int, scenario: str, period: float, voltage: str) -> None:
        self.venv = make_sb3_vec_env(env_id, n, seed=0, scenario=scenario, control_period=period)
        self.block = np.random.default_rng(0).uniform(-1.0, 1.0, (64, n, 1)).astype(np.float32)
        if voltage == "zero":
            self.block[:] = 0.0
        self.best, self.ended_per_k = 0.0, 0.0

    def time(self, seconds: float) -> None:
        """One run of ``seconds`` after a reset and a warm-up (compilation and caches)."""
        venv, block = self.venv, self.block
        venv.reset()
        for k in range(8):
            venv.step(block[k])
        venv.reset()
        steps, ended, t0 = 0, 0, time.perf_counter()
        while True:
            for k in range(len(block)):
                _, _, dones, _ = venv.step(block[k])
                ended += int(dones.sum())
            steps += len(block)
            el = time.perf_counter() - t0
            if el >= seconds:
                break
        n = venv.num_envs
        self.best = max(self.best, steps * n / el)
        self.ended_per_k = 1000 * ended / (steps * n)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env-id", default="pma_gym/PMAJoint-v0")
    ap.add_argument("--envs", type=int, default=256, help="plants in the batch (default 256)")
    ap.add_argument("--control-period", type=float, default=0.01, help="agent step, s (default 0.01)")
    ap.add_argument("--fixed", default="thesis-6", help="fixed scenario of the no-reset row")
    ap.add_argument("--thesis", default="thesis-8", help="fixed scenario of the random-voltage row")
    ap.add_argument("--seconds", type=float, default=2.0, help="timed seconds per run (default 2)")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per row, best kept (default 3)")
    ap.add_argument("--ppo-steps", type=int, default=3 * 64 * 256,
                    help="timed PPO timesteps per row (default three rollouts of 256 envs)")
    ap.add_argument("--ppo-rounds", type=int, default=1,
                    help="rounds of PPO runs (random, fixed, fixed, random), their means kept (default 1)")
    ap.add_argument("--no-ppo", action="store_true", help="skip the PPO rows")
    args = ap.parse_args(argv)
    n, period = args.envs, args.control_period
    given = " ".join(argv if argv is not None else sys.argv[1:])
    print(f"# python benchmarks/reset_speed.py {given}".rstrip())
    print(f"# {platform.machine()}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    print(f"# {args.env_id}, {n} plants, {period * 1000:g} ms agent step, best of {args.repeats} x "
          f"{args.seconds:g} s, the rows alternated")
    print()
    print("| measurement | agent-steps/s | episodes ended per 1000 agent-steps |")
    print("|---|---|---|")
    rows = [("random voltages, scenario 'random'", "random", "random"),
            (f"zero voltage, scenario {args.fixed!r} (full episodes)", args.fixed, "zero"),
            (f"random voltages, scenario {args.thesis!r}", args.thesis, "random")]
    runs = [EnvRun(args.env_id, n, scenario, period, voltage) for _, scenario, voltage in rows]
    for r in range(args.repeats):  # the rows alternate, so a change of the machine's load hits all
        for (label, _, _), run in zip(rows, runs, strict=True):
            _progress(f"{label}, run {r + 1} of {args.repeats}")
            run.time(args.seconds)
    for (label, _, _), run in zip(rows, runs, strict=True):
        print(f"| {label} | {run.best:,.0f} | {run.ended_per_k:.1f} |", flush=True)
        run.venv.close()
    rates = [run.best for run in runs]
    print(f"| ratio random / full episodes (target >= 25 %) | {rates[0] / rates[1]:.1%} | |")
    if not args.no_ppo:
        print()
        print(f"| PPO (n_steps 64, batch 2048, 5 epochs), mean of {2 * args.ppo_rounds} | timesteps/s |")
        print("|---|---|")
        ppo: dict[str, list[float]] = {"random": [], args.fixed: []}
        # order random, fixed, fixed, random per round: a steady drift of the load cancels in the means
        for r in range(args.ppo_rounds):
            for scenario in ("random", args.fixed, args.fixed, "random"):
                _progress(f"PPO on {scenario!r}, {args.ppo_steps} timesteps, round {r + 1}")
                def make(s: str = scenario) -> object:
                    return make_sb3_vec_env(args.env_id, n, seed=0, scenario=s, control_period=period)
                ppo[scenario].append(ppo_rate(make, args.ppo_steps, 64, batch_size=2048, n_epochs=5))
        means = {scenario: float(np.mean(rates)) for scenario, rates in ppo.items()}
        for scenario, rates in ppo.items():
            runs = ", ".join(f"{x:,.0f}" for x in rates)
            print(f"| scenario {scenario!r} | {means[scenario]:,.0f} ({runs}) |", flush=True)
        print(f"| ratio random / fixed (target >= 0.8x) | {means['random'] / means[args.fixed]:.2f}x |")
    print()
    print(f"# load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
