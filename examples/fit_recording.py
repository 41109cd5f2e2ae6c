"""Fit the model to a recording (pma_gym.sysid): here the model with changed parameters stands in
for a rig, read by noisy sensors; on a rig, play the excitation and record t, u, p, z instead.

    python examples/fit_recording.py --out out/examples

The same loop on the command line: `pma-gym excite` and `pma-gym identify`
(docs/identification.md).
"""

from __future__ import annotations

import numpy as np
from _common import parse_args

from pma_gym.model.sensors import Sensors
from pma_gym.params import PMAParams
from pma_gym.sysid import excitation, fit, load_recording, record
from pma_gym.sysid.data import write_csv
from pma_gym.sysid.excitation import read_sensors

DT = 1e-3
#: the stand-in rig: Table 4.1 with these changes, which the fit is to find
RIG = {"c": 1.3e-7, "chi": 1.0, "K": 52.0, "C": 14.0}


def main() -> None:
    args = parse_args(__doc__)
    duration, names = (3.0, list(RIG)) if args.quick else (10.0, list(RIG))
    # 1. the excitation voltage, added to a stabilising feedback on the rig
    u = excitation("random-steps", amplitude=0.8, duration=duration, dt=DT, seed=0)
    # 2. "the rig": the model with RIG's parameters, read by sensors with 200 Pa / 10 um of noise
    columns = record("length", u, PMAParams().with_changes(**RIG), DT)
    sensors = Sensors(pressure_noise=200.0, length_noise=1e-5, velocity=False)
    path = args.out / "recorded.csv"
    write_csv(path, read_sensors(columns, sensors, np.random.default_rng(1)))
    # 3. load and check the recording, fit the chosen parameters (the rest keep Table 4.1)
    result = fit(load_recording(path, "length"), names)
    print(f"{path}: {len(u)} samples; fitted against the rig's true values")
    for name, est in result.estimates.items():
        verdict = "identifiable" if est.identifiable else f"not identifiable ({est.note})"
        print(f"  {name:4s} {est.value:.5g}  95 % interval [{est.low:.5g}, {est.high:.5g}]  "
              f"true {RIG[name]:.5g}  {verdict}")
    print(f"residual RMS: p {result.residual_rms['p']:.4g} Pa, z {result.residual_rms['z']:.4g} m")


if __name__ == "__main__":
    main()
