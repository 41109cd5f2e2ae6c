"""Throughput of this checkout against another revision of the package, alternated in one run.

    git worktree add /tmp/pma-old <commit>      # the revision to compare against
    python benchmarks/compare_revisions.py /tmp/pma-old --rounds 3

Each round runs ``benchmarks/throughput.py`` (the rows of the single env, the batched env and the
flatness controller in the loop; no PPO) once with the other tree's code and once with this one,
in that order, each in its own process with its own tree first on ``PYTHONPATH``. The table gives
per row the median over the rounds of each side and their ratio (this / other), and the ratio of
the best figures. Alternating spreads a change of the machine's load over both sides; the load
average is printed, and a ratio within a few per cent of 1 on a loaded machine is noise.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
ROW = re.compile(r"^\| (?P<name>[^|]+?) \| (?P<ours>[\d,.]+) \|")


def revision(tree: Path) -> str:
    """The short git revision of the checkout ``tree``, or "another revision" outside git."""
    git = ["git", "-C", str(tree), "rev-parse", "--short", "HEAD"]
    out = subprocess.run(git, capture_output=True, text=True)
    return out.stdout.strip() if out.returncode == 0 else "another revision"


def run_tree(tree: Path, args: list[str]) -> dict[str, float]:
    """The 'ours' column of every row ``throughput.py`` of ``tree`` prints, by row name."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, str(tree / "benchmarks" / "throughput.py"), *args], env=env,
                         capture_output=True, text=True, check=True, cwd=tree).stdout
    rows = {}
    for line in out.splitlines():
        m = ROW.match(line)
        if m and m["name"] != "measurement":
            rows[m["name"]] = float(m["ours"].replace(",", ""))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("other", type=Path, help="a checkout of the other revision (e.g. a git worktree)")
    ap.add_argument("--rounds", type=int, default=3, help="alternations of other, this (default 3)")
    ap.add_argument("--plant", choices=("joint", "length"), default="joint")
    ap.add_argument("--sizes", default="1,4096", help="batch sizes N (default 1,4096)")
    ap.add_argument("--seconds", type=float, default=0.4, help="time per measurement (default 0.4)")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error(f"--rounds {args.rounds}: must be at least 1")
    if not (args.other / "benchmarks" / "throughput.py").is_file():
        ap.error(f"{args.other}: no benchmarks/throughput.py there; give a checkout of this project")
    bench = ["--plant", args.plant, "--sizes", args.sizes, "--seconds", str(args.seconds), "--skip-ppo"]
    runs: dict[str, list[dict[str, float]]] = {"other": [], "this": []}
    for k in range(args.rounds):
        for side, tree in (("other", args.other.resolve()), ("this", HERE)):
            print(f"round {k + 1}/{args.rounds}: {side} ({tree.name}) ...", file=sys.stderr, flush=True)
            runs[side].append(run_tree(tree, bench))
    rows = [name for name in runs["this"][0] if all(name in r for r in runs["other"])]
    # the other tree by its revision, not by where it sits on this machine
    print(f"# python benchmarks/compare_revisions.py <checkout of {revision(args.other)}> "
          f"--rounds {args.rounds} --plant {args.plant} --sizes {args.sizes} --seconds {args.seconds}")
    print(f"# load average at the end {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs\n")
    print("| measurement | other (median) | this (median) | this/other median | this/other best |")
    print("|---|---|---|---|---|")
    for name in rows:
        a = [r[name] for r in runs["other"]]
        b = [r[name] for r in runs["this"]]
        print(f"| {name} | {statistics.median(a):,.0f} | {statistics.median(b):,.0f} | "
              f"{statistics.median(b) / statistics.median(a):.2f} | {max(b) / max(a):.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
