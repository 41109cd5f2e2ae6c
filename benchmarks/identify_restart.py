"""One recovery seed fitted from Table 4.1, from the rig's true values, and restarted from its own
estimate: is a miss the data's or the fit's (a local minimum of the path from Table 4.1)?

The rig and recording of ``tests/test_sysid.py::synthetic``; every fit without the window-phase
refits and with 50 bootstrap replicates (the estimates do not depend on either). Prints each fit's
residual variance (in noise variances), its left-out windows and the errors.
Run: ``python benchmarks/identify_restart.py [SEED] [RESTARTS]`` (default 111 3; about 30 s a fit).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_sysid import NAMES, NOMINAL, synthetic  # noqa: E402

from pma_gym.sysid.fit import fit  # noqa: E402


def show(label: str, res, true) -> None:
    errors = " ".join(f"{n} {100 * (res.estimates[n].value / getattr(true, n) - 1):+.2f}%" for n in NAMES)
    print(f"{label}: s2 {res.info['residual_variance']:.3f}, left-out windows "
          f"{res.info['outlier_windows']}, {errors}", flush=True)


def main(seed: int = 111, restarts: int = 3) -> None:
    true, rec = synthetic(seed)
    show("from the truth", fit(rec, NAMES, NOMINAL, initial=true, phases=False, n_boot=50), true)
    res = fit(rec, NAMES, NOMINAL, phases=False, n_boot=50)
    show("from Table 4.1", res, true)
    for k in range(restarts):
        res = fit(rec, NAMES, NOMINAL, initial=res.params, phases=False, n_boot=50)
        show(f"restart {k + 1} from the last estimate", res, true)


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
