"""``pma-gym excite`` and ``pma-gym identify``: record-ready excitation, and fitting a recording.

``excite`` writes the excitation voltage (t, u) for a rig; with ``--simulate`` it runs the signal
through the model (the stand-in rig of ``pma_gym.sysid.excitation``) and writes a "recorded" CSV
(t, u, p, z or alpha) as the envs' sensor model (``pma_gym.model.sensors.Sensors``: white noise,
then an ADC step) reads it. ``identify`` fits chosen parameters to such a CSV and writes a
report, a plot and the fitted parameters as YAML that ``gym.make(..., params=...)`` and
``pma-gym train/benchmark --params`` take.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np


def register(subparsers) -> None:
    from pma_gym.plants import supporting
    from pma_gym.sysid.excitation import KINDS
    from pma_gym.sysid.fit import FITTABLE

    if "excite" in subparsers.choices:  # both commands come from this one module
        return
    ex = subparsers.add_parser("excite", help="write an excitation signal (and optionally simulate it)",
                               description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ex.add_argument("--kind", choices=KINDS, default="steps", help="signal kind (default steps)")
    ex.add_argument("--amplitude", type=float, default=0.8, help="voltage amplitude [V] (default 0.8)")
    ex.add_argument("--duration", type=float, default=10.0, help="length [s] (default 10)")
    ex.add_argument("--dt", type=float, default=1e-3, help="sample time [s] (default 0.001)")
    ex.add_argument("--seed", type=int, default=0)
    ex.add_argument("--plant", choices=supporting("identifiable"), default="length")
    ex.add_argument("--out", default="out/identify/excitation.csv",
                    help="CSV to write (default out/identify/excitation.csv)")
    ex.add_argument("--simulate", action="store_true",
                    help="simulate the rig, the signal added to a stabilising state feedback; write the "
                         "applied voltage and the sensors' readings: t,u,p,z|alpha")
    ex.add_argument("--params", help="YAML of the simulated rig's parameters (overrides of Table 4.1)")
    ex.add_argument("--noise-p", type=float, default=200.0, help="pressure noise std [Pa] (default 200)")
    ex.add_argument("--noise-y", type=float, default=None,
                    help="length [m] / angle [rad] noise std (default 1e-5 m / 2e-4 rad)")
    ex.add_argument("--res-p", type=float, default=50.0, help="pressure resolution [Pa] (default 50)")
    ex.add_argument("--res-y", type=float, default=None,
                    help="length / angle resolution (default 5e-6 m / 1e-4 rad)")
    ex.set_defaults(func=run_excite)

    idf = subparsers.add_parser("identify", help="fit plant parameters to a recorded CSV",
                                description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    idf.add_argument("data", help="CSV with columns t, u, p and z (length) or alpha (joint)")
    idf.add_argument("--plant", choices=supporting("identifiable"), default="length")
    idf.add_argument("--fit", default="c,chi,K,C,F_thr",
                     help=f"comma-separated parameters to fit, from {','.join(FITTABLE)} "
                          "(default c,chi,K,C,F_thr)")
    idf.add_argument("--params", help="YAML of known parameters (overrides of Table 4.1; a fitted one "
                                      "starts from its value there)")
    idf.add_argument("--window", type=float, default=0.1, help="last shooting window [s] (default 0.1)")
    idf.add_argument("--u-max", type=float, default=5.0, help="valve voltage range [V] (default 5)")
    idf.add_argument("--out", default="out/identify", help="output folder (default out/identify)")
    idf.set_defaults(func=run_identify)


def run_excite(args: argparse.Namespace) -> int:
    from pma_gym.model.sensors import Sensors
    from pma_gym.paramfile import load_params
    from pma_gym.params import PMAParams
    from pma_gym.plants import plant_kind
    from pma_gym.sysid.data import write_csv
    from pma_gym.sysid.excitation import excitation, read_sensors, record

    u = excitation(args.kind, args.amplitude, args.duration, args.dt, args.seed)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not args.simulate:
        write_csv(out, {"t": np.arange(len(u)) * args.dt, "u": u})
        print(f"wrote {out} ({len(u)} samples; add u to the output of the rig's stabilising controller)")
        return 0
    params = PMAParams().with_changes(**load_params(args.params))
    key = plant_kind(args.plant).output_key
    noise_y = args.noise_y if args.noise_y is not None else (1e-5 if key == "z" else 2e-4)
    res_y = args.res_y if args.res_y is not None else (5e-6 if key == "z" else 1e-4)
    flags = {"--noise-p": args.noise_p, "--res-p": args.res_p, "--noise-y": noise_y, "--res-y": res_y}
    for flag, value in flags.items():
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{flag} = {value!r} is not allowed; it must be a finite number >= 0")
    sensors = Sensors(pressure_noise=args.noise_p, pressure_resolution=args.res_p, length_noise=noise_y,
                      length_resolution=res_y, velocity=False)
    cols = record(args.plant, u, params, args.dt)
    rng = np.random.default_rng(args.seed + 1)
    rec = read_sensors({k: cols[k] for k in ("t", "u", "p", key)}, sensors, rng)
    write_csv(out, rec)
    print(f"wrote {out} ({len(u)} samples of t, u, p, {key}; simulated rig read by pma_gym.model.sensors: "
          f"p noise {args.noise_p:g} Pa, ADC step {args.res_p:g} Pa; {key} noise {noise_y:g}, "
          f"ADC step {res_y:g})")
    return 0


def _plot(res, rec, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w = res.simulated.shape[1]
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(9, 5))
    for i, s in enumerate(res.windows):
        t = rec.t[s:s + w]
        label = "simulated (windows)" if i == 0 else None
        ax[0].plot(t, res.simulated[1, :, i] * 1e3, "C1", lw=1, label=label)
        ax[1].plot(t, res.simulated[0, :, i] / 1e5, "C1", lw=1)
    ax[0].plot(rec.t, rec.z * 1e3, "C0", lw=0.6, alpha=0.7, label="measured", zorder=0)
    ax[1].plot(rec.t, rec.p / 1e5, "C0", lw=0.6, alpha=0.7, zorder=0)
    ax[0].set_ylabel("length z [mm]")
    ax[1].set_ylabel("pressure p [bar]")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def report_table(res) -> str:
    """The Markdown table of the estimates."""
    lines = ["| parameter | estimate | 95 % interval | identifiable |", "|---|---|---|---|"]
    for e in res.estimates.values():
        if e.identifiable:
            lines.append(f"| {e.name} | {e.value:.5g} | [{e.low:.5g}, {e.high:.5g}] | yes |")
        else:
            lines.append(f"| {e.name} | - | - | no: {e.note} |")
    return "\n".join(lines)


def run_identify(args: argparse.Namespace) -> int:
    import yaml

    from pma_gym.paramfile import load_params
    from pma_gym.params import PMAParams
    from pma_gym.sysid.data import load_recording
    from pma_gym.sysid.fit import check_names, fit

    names = check_names([n.strip() for n in args.fit.split(",") if n.strip()])
    base = load_params(args.params)
    nominal = PMAParams().with_changes(**base)
    rec = load_recording(args.data, args.plant, nominal, args.u_max, n_params=len(names))
    print(f"fitting {names} to {len(rec.t)} samples ({rec.t[-1] - rec.t[0]:.2f} s) ...")
    res = fit(rec, names, nominal, window=args.window)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fitted = {**{k: float(v) for k, v in base.items()}, **res.fitted()}
    with open(out / "params.yaml", "w") as fh:
        yaml.safe_dump(fitted, fh, sort_keys=False)
    _plot(res, rec, out / "fit.png")
    table = report_table(res)
    stats = (f"residual RMS: p {res.residual_rms['p']:.4g} Pa, z {res.residual_rms['z']:.4g} m "
             f"(noise estimated from the data: p {res.noise['p']:.4g} Pa, z {res.noise['z']:.4g} m); "
             f"{len(res.windows)} windows of {res.info['window_samples']} samples "
             f"({len(res.info['outlier_windows'])} left out as outliers); "
             f"{res.nfev} evaluations; simulated {res.plant_steps} plant steps in "
             f"{res.seconds_simulating:.2f} s")
    skipped = [n for n, e in res.estimates.items() if not e.identifiable]
    note = (f"\nNot identifiable from this recording (left out of params.yaml, so they keep their "
            f"Table 4.1 / --params values): {', '.join(skipped)}\n" if skipped else "")
    text = f"# Identification of {args.data}\n\n{table}\n\n{stats}\n{note}"
    (out / "report.md").write_text(text)
    print(table)
    print(stats)
    if note:
        print(note.strip())
    print(f"wrote {out / 'report.md'}, {out / 'fit.png'}, {out / 'params.yaml'}")
    return 0 if all(math.isfinite(e.value) for e in res.estimates.values()) else 1
