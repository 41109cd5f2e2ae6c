"""Where in an episode a policy's tracking error lies: RMS error per time window of one scenario.

For each policy (a baseline name or an agent folder) prints the RMS error from 0.5 s, the RMS error
in each window (default: the thesis' parameter-step times 3 s and 6 s split the episode) and the mean
size of the voltage's change per 10 ms in each window, which shows chattering.

Usage: python scripts/error_windows.py POLICY [POLICY ...] [--scenario thesis-10] [--edges 0.5 3 6 9]
"""

from __future__ import annotations

import argparse

import numpy as np

from pma_gym.apps.benchmark import PolicySpec, resolve, scenario_names
from pma_gym.evaluation import run_one
from pma_gym.params import PMAParams


def windows(t: np.ndarray, e: np.ndarray, u: np.ndarray, edges: list[float]) -> list[tuple[float, float]]:
    """(RMS error, mean |change of U| per 10 ms) in each window [edges[i], edges[i+1])."""
    out = []
    step = max(1, int(round(0.01 / (t[1] - t[0]))))  # the grid's samples per 10 ms
    tu, du = t[::step][1:], np.abs(np.diff(u[::step]))
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        m, mu = (t >= a) & (t < b), (tu >= a) & (tu < b)
        out.append((float(np.sqrt(np.mean(e[m] ** 2))), float(du[mu].mean())))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("policies", nargs="+",
                   help="baseline names (flatness-oracle, pid@10ms, ...) or agent folders")
    p.add_argument("--scenario", default="thesis-10", help="a benchmark scenario (default thesis-10)")
    p.add_argument("--edges", type=float, nargs="+", default=[0.5, 3.0, 6.0, 9.0],
                   help="window edges in s, increasing (default 0.5 3 6 9)")
    args = p.parse_args()
    if len(args.edges) < 2 or any(b <= a for a, b in zip(args.edges[:-1], args.edges[1:], strict=True)):
        p.error(f"--edges {args.edges} must be at least two increasing times")
    try:
        sc = resolve(scenario_names([args.scenario])[0], 0)
    except ValueError as exc:
        p.error(str(exc))
    if args.edges[0] < 0 or args.edges[-1] > sc.duration:
        p.error(f"--edges {args.edges} must lie within the episode, 0 ... {sc.duration:g} s")
    heads = [f"[{a:g}, {b:g}) s" for a, b in zip(args.edges[:-1], args.edges[1:], strict=True)]
    print(f"{args.scenario}: RMS error x 1000 (mrad on the joint, mm on the length plant) from 0.5 s"
          " and per window, each with the mean |change of U| per 10 ms")
    print("policy".ljust(44) + "from 0.5 s " + " ".join(h.rjust(18) for h in heads))
    for spec in args.policies:
        pol = PolicySpec(spec)
        row, tr = run_one(pol.build(sc, PMAParams()), sc, 0)
        cells = " ".join(f"{r * 1e3:8.2f} {du:8.3f} V" for r, du in windows(tr.t, tr.error, tr.u, args.edges))
        print(f"{spec:44s}{row['rms_error_from_0.5s'] * 1e3:9.2f}  {cells}", flush=True)


if __name__ == "__main__":
    main()
