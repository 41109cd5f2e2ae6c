"""Recovery and interval coverage of ``pma_gym.sysid.fit`` over seeded synthetic recordings.

Each seed draws a rig 20-40 % off Table 4.1 (``tests/test_sysid.py::synthetic``: 10 s of
random steps held 0.1-0.4 s, ``--kind random-steps``; sensor noise p 200 Pa / 50 Pa steps, z 10 um
/ 5 um steps), fits c, chi, K, C, F_thr, zdot_thr and prints the errors ('*': the 95 % interval
covers the truth, '(u)': reported unidentifiable), then a summary. About 40 s per seed on 2 shared cores.
Run: ``python benchmarks/identify_recovery.py [FIRST_SEED] [LAST_SEED_EXCLUSIVE]`` (default 100 120).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_sysid import NAMES, NOMINAL, synthetic  # noqa: E402

from pma_gym.sysid.fit import fit  # noqa: E402

LIMITS = {"c": 0.02, "chi": 0.02, "K": 0.02, "C": 0.02, "F_thr": 0.10, "zdot_thr": 0.10}


def main(first: int = 100, last: int = 120) -> None:
    rows = []
    start = time.perf_counter()
    for seed in range(first, last):
        t0 = time.perf_counter()
        true, rec = synthetic(seed)
        res = fit(rec, NAMES, NOMINAL)
        row = {}
        text = [f"seed {seed} {time.perf_counter() - t0:.1f}s s2 {res.info['residual_variance']:.3f}"]
        for n in NAMES:
            e, tv = res.estimates[n], getattr(true, n)
            cov = bool(e.identifiable and e.low <= tv <= e.high)
            row[n] = (e.value / tv - 1, cov, e.identifiable)
            text.append(f"{n} {100 * row[n][0]:+.2f}%{'*' if cov else ' '}{'' if e.identifiable else '(u)'}")
        rows.append(row)
        print(" ".join(text), flush=True)
    print(f"{len(rows)} seeds in {time.perf_counter() - start:.0f} s")
    hits = 0
    for n in NAMES:
        err = np.array([abs(r[n][0]) for r in rows])
        covered = sum(r[n][1] for r in rows)
        missed = sum(r[n][2] and not r[n][1] for r in rows)
        hits += covered if n != "zdot_thr" else 0
        print(f"{n}: within {100 * LIMITS[n]:g} % in {int(np.sum(err < LIMITS[n]))}/{len(rows)}, "
              f"max {100 * err.max():.2f} %, interval covers {covered}/{len(rows)}, "
              f"identifiable {sum(r[n][2] for r in rows)}/{len(rows)}, "
              f"identifiable but missed {missed}/{len(rows)}")
    both = sum(all(abs(r[n][0]) < LIMITS[n] for n in ("c", "chi", "K", "C", "F_thr")) for r in rows)
    print(f"c, chi, K, C within 2 % and F_thr within 10 % on {both}/{len(rows)} seeds; "
          f"intervals of c, chi, K, C, F_thr cover the truth in {hits}/{5 * len(rows)}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
