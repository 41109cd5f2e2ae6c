"""Does the fit's end depend on rounding? The joint recovery recording of the tests fitted with
the compiled and the numpy backend (other operation order, other last bits), with the recorded
pressure scaled by 1 +- 1e-13, and from the rig's true values instead of Table 4.1.

The rig and recording of ``tests/test_sysid.py::synthetic(1, "joint")`` (c, chi, K, C fitted);
every fit without the window-phase refits and with 10 bootstrap replicates (the estimates do not
depend on either). Prints each fit's residual variance (in noise variances), the errors and the
product c*chi, which the recording determines far better than c and chi apart.
Run: ``python benchmarks/identify_rounding.py [--skip-numpy]`` (about 1 minute a fit, the numpy
backend about 5).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_sysid import NOMINAL, synthetic  # noqa: E402

from pma_gym.sysid.fit import fit  # noqa: E402

NAMES = ["c", "chi", "K", "C"]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--skip-numpy", action="store_true", help="leave out the (slow) numpy-backend fit")
    args = ap.parse_args(argv)
    true, rec = synthetic(1, "joint", NAMES)
    runs = [("compiled backend, from Table 4.1", rec, None, "auto")]
    if not args.skip_numpy:
        runs.append(("numpy backend, from Table 4.1", rec, None, "numpy"))
    runs += [(f"pressure x (1 {s} 1e-13)", dataclasses.replace(rec, p=rec.p * (1 + f * 1e-13)), None, "auto")
             for s, f in (("+", 1.0), ("-", -1.0))]
    runs.append(("from the true values", rec, true, "auto"))
    for label, r, start, backend in runs:
        res = fit(r, NAMES, NOMINAL, initial=start, backend=backend, phases=False, n_boot=10)
        est = res.estimates
        errors = " ".join(f"{n} {100 * (est[n].value / getattr(true, n) - 1):+.3f}%" for n in NAMES)
        product = est["c"].value * est["chi"].value / (true.c * true.chi) - 1
        print(f"{label}: s2 {res.info['residual_variance']:.9f}, {errors}, c*chi {100 * product:+.3f}%",
              flush=True)


if __name__ == "__main__":
    main()
