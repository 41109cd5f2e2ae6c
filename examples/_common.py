"""What the examples share: the command line (--quick, --out) and where the figures go."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path


def parse_args(doc: str) -> argparse.Namespace:
    """``--quick`` (a tiny budget, for a first run and the tests) and ``--out`` (default: a new
    temporary folder, so an example never writes into the repository unless told to)."""
    p = argparse.ArgumentParser(description=doc.strip().splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a tiny budget: runs in seconds, proves nothing")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: a new temporary folder)")
    args = p.parse_args()
    args.out = Path(tempfile.mkdtemp(prefix="pma_gym_example_")) if args.out is None else args.out
    args.out.mkdir(parents=True, exist_ok=True)
    return args
