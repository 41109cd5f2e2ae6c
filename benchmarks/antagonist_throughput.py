"""Throughput of the antagonistic joint's batched env on numba and numpy against the one-muscle
joint's ``PMAVectorEnv`` (numba), in one run, and where the antagonist env's step time goes.

    python benchmarks/antagonist_throughput.py             # N = 4096, about a minute
    python benchmarks/antagonist_throughput.py --n 256     # another batch size

The env-step rates use ``throughput.py``'s loop (zero voltage, autoreset, default scenario; best
of ``--repeats`` timed runs of ``--seconds``). The breakdown times the parts of one
``AntagonistEngine.step`` (and the env's observation and info) separately, each the median of
``--calls`` calls on the batch as the zero-voltage loop leaves it.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable

import numpy as np
from throughput import _best_rate, vector_loop

from pma_gym.envs.antagonist import PMAAntagonistVectorEnv
from pma_gym.envs.vector import PMAVectorEnv
from pma_gym.model import fast


def _median_us(fn: Callable[[], object], calls: int) -> float:
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e6 * float(np.median(times))


def breakdown(n: int, backend: str, calls: int) -> dict[str, float]:
    """Microseconds per call of each part of the antagonist env's step at N = n on ``backend``."""
    envs = PMAAntagonistVectorEnv(n, backend=backend)
    envs.reset(seed=0)
    zeros = np.zeros((n, 2))
    for _ in range(20):  # warm up (compilation, caches) and leave the start state
        envs.step(zeros)
    eng = envs.engine
    state = eng.theta.copy(), eng.omega.copy(), eng.p1.copy(), eng.p2.copy()
    code = eng.outcome(*state)
    parts = {
        "integrator (antagonist.step or its kernel)": lambda: eng._transition(zeros),
        "outcome (termination codes)": lambda: eng.outcome(*state),
        "references": eng.references,
        "observation": eng.observation,
        "info": lambda: envs._info(code),
        "whole env step": lambda: envs.step(zeros),
    }
    return {name: _median_us(fn, calls) for name, fn in parts.items()}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4096, help="batch size N")
    ap.add_argument("--seconds", type=float, default=0.5, help="time per measurement")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--calls", type=int, default=50, help="calls per part in the breakdown")
    args = ap.parse_args(argv)
    if not fast.HAVE_NUMBA:
        raise SystemExit("numba is not installed: this benchmark compares the numba and numpy backends")
    n, sec, rep = args.n, args.seconds, args.repeats
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"# N = {n}, default scenarios, zero voltage, best of {rep} x {sec:g} s\n")
    rates = {
        "antagonist, numba": _best_rate(vector_loop(PMAAntagonistVectorEnv(n, backend="numba")), sec, rep),
        "antagonist, numpy": _best_rate(vector_loop(PMAAntagonistVectorEnv(n, backend="numpy")), sec, rep),
        "one-muscle joint PMAVectorEnv, numba": _best_rate(
            vector_loop(PMAVectorEnv(n, plant="joint", backend="numba")), sec, rep),
    }
    ref = rates["one-muscle joint PMAVectorEnv, numba"]
    print("| batched env | env-steps/s | vs one-muscle joint (numba) |")
    print("|---|---|---|")
    for name, rate in rates.items():
        print(f"| {name} | {rate:,.0f} | {rate / ref:.2f}x |")
    print(f"\nantagonist numba / numpy: {rates['antagonist, numba'] / rates['antagonist, numpy']:.2f}x\n")

    parts = {b: breakdown(n, b, args.calls) for b in ("numba", "numpy")}
    print(f"| part of the antagonist env step, N = {n} | numba, us | numpy, us |")
    print("|---|---|---|")
    for name in parts["numba"]:
        print(f"| {name} | {parts['numba'][name]:,.0f} | {parts['numpy'][name]:,.0f} |")
    print(f"\n# load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
