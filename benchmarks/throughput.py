"""Throughput of the PMA envs, measured side by side in one run.

    python benchmarks/throughput.py            # full table, about 1-2 minutes
    python benchmarks/throughput.py --quick    # smaller sizes, a few seconds per row

Rows:
1. single env ``step`` rate against gymnasium's ``Pendulum-v1``, both from ``gym.make`` and run
   through the same loop (``step``; ``reset`` when an episode ends);
2. the batched ``PMAVectorEnv`` at N envs in env-steps/s against gymnasium's ``SyncVectorEnv`` over
   the single env at the same N (same loop, zero voltage, autoreset);
3. the flatness controller (``FlatnessController.act_batch``) in the loop over the batch;
4. SB3 PPO training throughput (timesteps/s) on the batched env (``make_sb3_vec_env``) against
   ``make_vec_env`` (``DummyVecEnv`` of ``train.wrappers.make_env``), same N and hyperparameters.

Each figure is the best of ``--repeats`` timed runs (other processes share the CPU; the load
average is printed). Rates are wall-clock, single process.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import pma_gym  # noqa: F401  (registers the ids)
from pma_gym.envs.vector import PMAVectorEnv
from pma_gym.model import fast
from pma_gym.plants import PLANTS, supporting


def _best_rate(run: Callable[[int], int], seconds: float, repeats: int) -> float:
    """Calls ``run(n)`` (returns how many env-steps it made) until ``seconds`` pass; best of repeats."""
    run(1)  # warm-up (compilation, caches)
    best = 0.0
    for _ in range(repeats):
        done, t0 = 0, time.perf_counter()
        n = 1
        while True:
            done += run(n)
            el = time.perf_counter() - t0
            if el >= seconds:
                break
            n = min(n * 2, 1 << 16)
        best = max(best, done / el)
    return best


def single_loop(env: gym.Env) -> Callable[[int], int]:
    env.reset(seed=0)
    a = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)

    def run(n: int) -> int:
        for _ in range(n):
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()
        return n

    return run


def vector_loop(envs: gym.vector.VectorEnv) -> Callable[[int], int]:
    envs.reset(seed=0)
    a = np.zeros(envs.action_space.shape, dtype=np.float32)

    def run(n: int) -> int:
        for _ in range(n):
            envs.step(a)
        return n * envs.num_envs

    return run


def controller_loop(envs: PMAVectorEnv, plant: str) -> Callable[[int], int]:
    from baselines.flatness import FlatnessController

    ctrl = FlatnessController(plant=plant)
    state = list(envs.reset(seed=0))

    def run(n: int) -> int:
        obs, info = state
        for _ in range(n):
            obs, _, _, _, info = envs.step(ctrl.act_batch(obs, info))
        state[:] = [obs, info]
        return n * envs.num_envs

    return run


def ppo_rate(make_venv: Callable[[], object], timesteps: int, n_steps: int, batch_size: int = 256,
             n_epochs: int = 1) -> float:
    """SB3 PPO timesteps/s on ``make_venv()`` after one warm-up rollout and update."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    venv = make_venv()
    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=batch_size, n_epochs=n_epochs, seed=0,
                device="cpu")
    model.learn(n_steps * venv.num_envs)  # warm-up: first rollout and update
    t0 = time.perf_counter()
    model.learn(timesteps, reset_num_timesteps=False)
    rate = timesteps / (time.perf_counter() - t0)
    venv.close()
    return rate


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plant", default="joint", choices=supporting("one_muscle"))
    ap.add_argument("--sizes", default="1,64,1024,4096", help="batch sizes N")
    ap.add_argument("--seconds", type=float, default=0.4, help="time per measurement")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ppo-envs", type=int, default=64)
    ap.add_argument("--ppo-steps", type=int, default=16384, help="timed PPO timesteps per run")
    ap.add_argument("--skip-ppo", action="store_true")
    ap.add_argument("--quick", action="store_true", help="sizes 1,64,1024, shorter runs")
    args = ap.parse_args(argv)
    if args.quick:
        args.sizes, args.seconds, args.repeats, args.ppo_steps = "1,64,1024", 0.2, 2, 4096
    sizes = [int(s) for s in args.sizes.split(",")]
    env_id = PLANTS[args.plant].env_id
    sec, rep = args.seconds, args.repeats

    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"numba {'yes' if fast.HAVE_NUMBA else 'no'}, load average {os.getloadavg()[0]:.2f}")
    print(f"# plant {args.plant}, default scenario, zero voltage, best of {rep} x {sec:g} s\n")

    print("| measurement | ours | baseline | ratio |")
    print("|---|---|---|---|")
    pend = _best_rate(single_loop(gym.make("Pendulum-v1")), sec, rep)
    for backend in (["numba"] if fast.HAVE_NUMBA else []) + ["numpy"]:
        ours = _best_rate(single_loop(gym.make(env_id, backend=backend)), sec, rep)
        print(f"| single env step/s ({backend}) vs Pendulum-v1 | {ours:,.0f} | {pend:,.0f} | "
              f"{ours / pend:.2f}x |")

    for n in sizes:
        envs = PMAVectorEnv(n, plant=args.plant)  # backend="auto"
        best, which = _best_rate(vector_loop(envs), sec, rep), envs.backend
        sync = gym.vector.SyncVectorEnv([lambda: gym.make(env_id) for _ in range(n)])
        base = _best_rate(vector_loop(sync), sec if n < 1024 else 2 * sec, 1 if n >= 1024 else rep)
        sync.close()
        print(f"| batched env-steps/s, N={n} ({which}) vs SyncVectorEnv | {best:,.0f} | {base:,.0f} | "
              f"{best / base:.1f}x |")

    n = max(sizes)
    if fast.HAVE_NUMBA:  # the plain numpy backend, for the gain of the numba kernels
        best = _best_rate(vector_loop(PMAVectorEnv(n, plant=args.plant, backend="numpy")), sec, rep)
        print(f"| batched env-steps/s, N={n} (numpy) vs SyncVectorEnv | {best:,.0f} | "
              f"{base:,.0f} | {best / base:.1f}x |")
        # both cores of the machine on the integrator step
        best = _best_rate(vector_loop(PMAVectorEnv(n, plant=args.plant, threads=2)), sec, rep)
        print(f"| batched env-steps/s, N={n} (numba, threads=2) vs SyncVectorEnv | {best:,.0f} | "
              f"{base:,.0f} | {best / base:.1f}x |")  # base: SyncVectorEnv at the same N, above
    auto = PMAVectorEnv(n, plant=args.plant)
    free = _best_rate(vector_loop(auto), sec, rep)
    with_ctrl = _best_rate(controller_loop(PMAVectorEnv(n, plant=args.plant), args.plant), sec, rep)
    print(f"| flatness controller in the loop, N={n}, env-steps/s (vs zero voltage) | {with_ctrl:,.0f} | "
          f"{free:,.0f} | {with_ctrl / free:.2f}x |")

    if not args.skip_ppo:
        from stable_baselines3.common.env_util import make_vec_env

        from pma_gym.envs.sb3 import make_sb3_vec_env
        from train.wrappers import make_env

        ne, ts = args.ppo_envs, args.ppo_steps
        n_steps = max(8, 2048 // ne)
        ours = ppo_rate(lambda: make_sb3_vec_env(env_id, ne, seed=0, scenario="random", control_period=0.01),
                        ts, n_steps)
        base = ppo_rate(lambda: make_vec_env(lambda: make_env(env_id, "random", 0.01), n_envs=ne, seed=0),
                        ts, n_steps)
        print(f"| SB3 PPO timesteps/s, N={ne}, 10 ms agent step: batched vs DummyVecEnv | {ours:,.0f} | "
              f"{base:,.0f} | {ours / base:.2f}x |")
    print(f"\n# load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
