"""How jagged the multiple-shooting cost is: its profile in K and c about the estimate.

Fits seed ``SEED`` of ``tests/test_sysid.py::synthetic`` (default 101), then prints the cost (in
residual variances, start states refitted at every point, the other parameters held) at K and c
times exp(-0.3 % ... +0.3 %) about the estimate. A smooth least-squares cost would rise as a
parabola, by a few residual variances over the 95 % interval; stick decisions that flip inside
the windows make it jump by hundreds. Run: ``python benchmarks/identify_staircase.py [SEED]``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_sysid import NAMES, NOMINAL, synthetic  # noqa: E402

from pma_gym.sysid.fit import fit  # noqa: E402
from pma_gym.sysid.problem import FitSetup  # noqa: E402


def main(seed: int = 101) -> None:
    true, rec = synthetic(seed)
    res = fit(rec, NAMES, NOMINAL)
    setup = FitSetup(rec, NOMINAL, (res.noise["p"], res.noise["z"]))
    logs = np.linspace(-0.003, 0.003, 13)
    for name in ("K", "c"):
        e = res.estimates[name]
        print(f"{name}: estimate {100 * (e.value / getattr(true, name) - 1):+.3f} % off the truth, "
              f"95 % interval {100 * math.log(e.low / e.value):+.3f} ... "
              f"{100 * math.log(e.high / e.value):+.3f} % about it")
        r, _ = setup.profile_windows(name, res.params, np.exp(logs), 0.1, res.info["states"])
        cost = np.sum(r * r, axis=(1, 2))
        print("  change [%]  " + " ".join(f"{100 * v:+7.3f}" for v in logs))
        print("  cost - min  " + " ".join(f"{v - cost.min():7.0f}" for v in cost))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
