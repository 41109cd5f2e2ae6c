"""The antagonistic joint's reference runs and static figures beside an independent prototype's
(docs/model.md 11.5, 11.6): what ``pma-gym antagonist`` reports.

Runs (each starting on its reference with the pressures of the flat parametrisation, 1 ms, exact
state): step 0 -> 0.8 rad, 0.5 Hz sine, co-contraction step at 0.5 rad, +30 % link mass and
inertia at 0.8 rad (the controller keeps the nominal values; model and measured theta''), the
0.25 / 0.15 / 0.10 s steps of the limit scan with and without the angle-first rule, its sines
(1, 2, 3 Hz; 0.5 Hz at 0.2 and 1.6 bar g) and the step with Karnopp friction on the joint.
Output (a) is the pressure sum, (b) the stiffness S. Errors in mrad over each run's window;
pressures in bar gauge, voltages in V over the whole run. The controller comes from the caller
(``make(measured, priority, output, valve)``), so this module imports no application.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from pma_gym.antagonist_runs import Run, Trace, figures, simulate, spec_runs, step_run
from pma_gym.model import antagonist as ant
from pma_gym.model.muscle import pressure_rate
from pma_gym.model.valve import VALVES
from pma_gym.params import PMAParams
from pma_gym.scenarios.antagonist import ANTAGONIST_RUNS

#: the prototype's standing error (J23) of the mass run with the model theta'', mrad
PROTOTYPE_STANDING_ERROR = -68.1
#: the scopes of the run batch: the required reference runs, or with the limit scan too
SCOPES = ("required", "all")

# the prototype's figures: rms / max [mrad], p1, p2 [bar g], u1, u2 [V], saturated steps, other
# (physical valve; thesis valve where it differs, from the prototype's brackets)
_STEP_A = "0.036 / 0.10 | 0.80..1.32 | 0.28..0.80 | 0..0.32 | -0.55..0 | none | S 0.129..0.135"
_STEP_B = "0.037 / 0.10 | 0.80..1.37 | 0.31..0.80 | 0..0.33 | -0.53..0 | none | p_bar 0.80..0.84"
_SINE = "0.030 / 0.04 | 0.49..1.11 | 0.49..1.11 | -0.31..0.19 | same | none | "
_COCON = "0.013 / 0.06 | 0.66..1.85 | 0.14..0.95 | -1.19..1.00 | -0.93..0.43 | none | y2 error "
_MASS = "| 1.32..1.38 | 0.22..0.28 | -0.05..0.11 | -0.13..0.03 | none | -68.1 = (J23)"
_MASS_M = ("| 1.32..1.42 | 0.19..0.28 | -0.04..0.57 | -0.74..0.02 | none | "
           "peak 6.9, within 1 mrad after 0.24 s")
PROTOTYPE = {
    ("step", "a"): _STEP_A,
    ("step", "b"): _STEP_B,
    ("sine", "a"): _SINE + "S 0.133..0.135",
    ("sine", "b"): _SINE + "p_bar 0.79..0.80",
    ("cocon", "a"): _COCON + "0.08 %",
    ("cocon", "b"): _COCON + "0.20 %",
    ("mass, model", "a"): "68.1 / 68.1 " + _MASS,
    ("mass, measured", "a"): "0.000 / 0.00 " + _MASS_M,
    ("step 0.25 s", "a"): "max 0.53 (thesis 0.46) | | | | -2.3 | 0 % |",
    ("step 0.15 s, no rule", "a"): "max 145 (thesis 17.6) | | | | | 5.5 % (thesis 1.3 %) | needs 0.55 N m",
    ("step 0.10 s, no rule", "a"): "max 472 (thesis 257) | | | | | 5.7 % (thesis 5.6 %) |",
    ("sine 1 Hz", "a"): "max 0.14 | | | | | 0 % | pendulum resonance near 1.4 Hz",
    ("sine 2 Hz", "a"): "max 0.26 | | | | | 0 % |",
    ("sine 3 Hz", "a"): "max 0.22 | | | | | 0 % |",
    ("sine at 0.2 bar", "a"): "max 0.19 | p min 0.00 | | u down to -3.7 | | 0 % |",
    ("sine at 1.6 bar, no rule", "a"): "max 6.4 | up to 2.06 | | | | 18.8 % |",
    ("step + Karnopp, model", "a"): "0.22 / 0.97 | as step | | | | none | 77 % of steps stuck",
    ("step + Karnopp, measured", "a"): "0.046 / 0.22 | as step | | | | none |",
}


def _named(run: Run, name: str) -> Run:
    return dataclasses.replace(run, name=name)


def batch(output: str, scope: str = "all") -> tuple[list[Run], np.ndarray, np.ndarray]:
    """The runs of one batch with their acceleration (True: measured) and angle-first flags.

    ``scope="required"``: the four reference runs (the mass run with both accelerations) and the
    0.15 s step with and without the angle-first rule; ``"all"`` adds the limit scan (output (a))."""
    runs = spec_runs()
    rows = [(runs["step"], True, True), (runs["sine"], True, True), (runs["cocon"], True, True),
            (_named(runs["mass"], "mass, measured"), True, True),
            (_named(runs["mass"], "mass, model"), False, True)]
    if scope == "required":
        rows += [(step_run(0.15, "step 0.15 s"), True, True),
                 (step_run(0.15, "step 0.15 s, no rule"), True, False)]
    elif output == "sigma":
        for d in (0.25, 0.15, 0.10):
            rows.append((step_run(d, f"step {d:.2f} s"), True, True))
            if d < 0.2:
                rows.append((step_run(d, f"step {d:.2f} s, no rule"), True, False))
        sines = ("sine 1 Hz", "sine 2 Hz", "sine 3 Hz", "sine at 0.2 bar", "sine at 1.6 bar")
        rows += [(runs[name], True, True) for name in sines]
        rows.append((_named(runs["sine at 1.6 bar"], "sine at 1.6 bar, no rule"), True, False))
    return [r for r, _, _ in rows], np.array([m for _, m, _ in rows]), np.array([p for _, _, p in rows])


def recovery(trace, i: int, t_step: float, tol: float = 1e-3) -> float:
    """Seconds after t_step until the angle error stays within tol."""
    err = np.abs(trace.theta[:, i] - trace.theta_ref[:, i])
    after = trace.t >= t_step
    outside = np.nonzero(after & (err > tol))[0]
    return float(trace.t[outside[-1]] - t_step) if outside.size else 0.0


def run_batch(make: Callable, valve: str, output: str, params: PMAParams, joint: ant.AntagonistParams,
              scope: str = "all") -> Trace:
    """The batch of ``batch(output, scope)`` under ``make(measured, priority, output, valve)``, the
    controller with nominal knowledge: the plant's own parameters but for the unannounced mass step."""
    runs, measured, rule = batch(output, scope)
    return simulate(runs, make(measured, rule, output, valve), params, joint, output, valve)


def karnopp_batch(make: Callable, valve: str, params: PMAParams, joint: ant.AntagonistParams) -> Trace:
    """The step with Karnopp friction on the joint, model and measured theta''."""
    runs = [_named(step_run(), "step + Karnopp, model"), _named(step_run(), "step + Karnopp, measured")]
    ctrl = make(np.array([False, True]), np.array([True, True]), "sigma", valve)
    return simulate(runs, ctrl, params, joint, "sigma", valve, friction="karnopp")


def rows(trace: Trace, output: str, params: PMAParams, joint: ant.AntagonistParams) -> list[str]:
    """The table rows of a batch, each with the prototype's figures beneath where it has them."""
    tag = "a" if output == "sigma" else "b"
    out = []
    for i, run in enumerate(trace.runs):
        f = figures(trace, i, params)
        if run.friction == "karnopp" or run.name.startswith("step + Karnopp"):
            stuck = ant.joint_stuck(trace.theta, trace.omega, trace.p1, trace.p2, params, joint,
                                    "karnopp")[:-1]
            out.append(_row(run.name, tag, f, f"{100 * np.mean(stuck[:, i]):.0f} % of steps stuck"))
            continue
        other = f"y2 error {f['y2_err']:.2f} %, smallest pull {f['pull']:.1f} N, slack steps {f['slack']}"
        other += (f", S {f['S'][0]:.3f}..{f['S'][1]:.3f}" if output == "sigma"
                  else f", p_bar {f['p_bar'][0]:.2f}..{f['p_bar'][1]:.2f}")
        if run.name == "mass, measured":
            other += f", peak {f['peak']:.1f}, within 1 mrad after {recovery(trace, i, run.mass_time):.2f} s"
        elif run.name == "mass, model":
            other += f", (J23) {1e3 * ant.standing_error(0.8, 0.3 * joint.m, params, joint):.1f}"
        out.append(_row(run.name, tag, f, other))
    return out


def must_hold(trace: Trace, params: PMAParams, joint: ant.AntagonistParams) -> list[tuple[str, str, bool]]:
    """The targets the reference runs must meet (output (a) batch): (claim, what is measured, holds)."""
    at = {run.name: i for i, run in enumerate(trace.runs)}
    fig = {name: figures(trace, i, params) for name, i in at.items()}
    step, sine, cocon = fig["step"], fig["sine"], fig["cocon"]
    back = recovery(trace, at["mass, measured"], trace.runs[at["mass, measured"]].mass_time)
    standing = fig["mass, model"]["final"]
    j23 = PROTOTYPE_STANDING_ERROR
    rule, none = fig["step 0.15 s"]["max"], fig["step 0.15 s, no rule"]["max"]
    return [
        ("step: rms <= 0.05 mrad and max <= 0.15 mrad", f"{step['rms']:.3f} / {step['max']:.3f} mrad",
         step["rms"] <= 0.05 and step["max"] <= 0.15),
        ("sine: rms <= 0.05 mrad", f"{sine['rms']:.3f} mrad", sine["rms"] <= 0.05),
        ("cocon: pressure-sum error <= 0.2 %", f"{cocon['y2_err']:.3f} %", cocon["y2_err"] <= 0.2),
        ("mass, measured theta'': back within 1 mrad within 0.3 s", f"{back:.3f} s", back <= 0.3),
        ("mass, model theta'': standing error = the prototype's (J23) within 1 %",
         f"{standing:.2f} against {j23:.1f} mrad",
         abs(standing - j23) <= 0.01 * abs(j23)),
        ("step 0.15 s: angle error smaller with the angle-first rule",
         f"max {rule:.1f} against {none:.1f} mrad",
         rule < none),
    ]


def _row(name: str, tag: str, f: dict, other: str) -> str:
    here = (f"{f['rms']:.3f} / {f['max']:.3g} | {f['p1'][0]:.2f}..{f['p1'][1]:.2f} | "
            f"{f['p2'][0]:.2f}..{f['p2'][1]:.2f} | {f['u1'][0]:.2f}..{f['u1'][1]:.2f} | "
            f"{f['u2'][0]:.2f}..{f['u2'][1]:.2f} | {f['sat']:.1f} % | {other}")
    ref = PROTOTYPE.get((name, tag), "")
    line = f"| {name} | ({tag}) | {here} |"
    return f"{line}\n|  | prototype | {ref} |" if ref else line


def static_lines(params: PMAParams, joint: ant.AntagonistParams) -> list[str]:
    """The static figures: stiffness, decoupling matrix, torque authority, standing error."""
    p0, bar = params.p0, 1e5
    out: list[str] = []
    out.append("stiffness at theta = 0 [N m/rad], p_bar 0.2 / 0.8 / 2.0 bar g:")
    kinds = (("S (fixed pressures)", ant.pressure_stiffness), ("closed valves", ant.closed_valve_stiffness))
    for name, fn in kinds:
        vals = [fn(0.0, p0 + pb * bar, p0 + pb * bar, params, joint) for pb in (0.2, 0.8, 2.0)]
        out.append(f"  {name}: " + " / ".join(f"{v:.3f}" for v in vals))
    out.append("decoupling matrix, theta [rad]: det/det(0), row-normalised condition number")
    for kind in ant.OUTPUTS:
        d0 = ant.decoupling_determinant(0.0, params, joint, kind)
        cells = []
        for th in (0.0, 0.4, 0.8, 1.2):
            d = np.array(ant.decoupling_matrix(th, params, joint, kind), dtype=float).reshape(2, 2)
            d = d / np.linalg.norm(d, axis=1, keepdims=True)
            cells.append(f"{th:.1f}: {ant.decoupling_determinant(th, params, joint, kind) / d0:.3f}, "
                         f"{np.linalg.cond(d):.2f}")
        out.append(f"  ({'a' if kind == 'sigma' else 'b'}) det(0) = {d0:.3g}; " + "; ".join(cells))
    for pb in (0.8, (params.ps - p0) / 2 / bar):
        lo, hi = ant.torque_authority(0.0, 2 * (p0 + pb * bar), params, joint)
        out.append(f"torque authority at theta = 0, p_bar {pb:.2f} bar g: {lo:.3f} .. {hi:.3f} N m")
    out.append(f"gravity torque at 1.2 rad: {ant.gravity_torque(1.2, params, joint):.3f} N m")
    t = np.arange(0.0, 2.0, 1e-4)
    for d in (0.25, 0.15, 0.10):  # the torque a step's reference needs against what the muscles give
        th, th1, th2, _ = step_run(d).theta(t)
        need = joint.J * th2 + joint.b * th1 + ant.gravity_torque(th, params, joint)
        lo, hi = ant.torque_authority(th, 2 * (p0 + 0.8 * bar), params, joint)
        outside = 100 * np.mean((need > hi) | (need < lo))
        out.append(f"step in {d:.2f} s: needs {need.min():.3f} .. {need.max():.3f} N m; "
              f"outside the authority at 0.8 bar g in {outside:.1f} % of the run")
    fast = ANTAGONIST_RUNS["antagonist-fast"]  # the catalogue's move near the torque limit
    th, th1, th2, _ = fast.theta(t)
    need = joint.J * th2 + joint.b * th1 + ant.gravity_torque(th, params, joint)
    lo, hi = ant.torque_authority(th, 2 * (p0 + fast.p_bar(t)[0]), params, joint)
    share = np.max(np.maximum(need / hi, need / lo))  # lo < 0 < hi at every angle of the move
    out.append(f"{fast.name}: needs up to {share:.2f} of the torque authority")
    out += feasibility_map(params, joint)
    cells = []
    for g in (0.02, 0.2, 2.0):  # |p'| at z_n, at rest, 5 V: how fast each valve moves a muscle
        p = params.p0 + g * 1e5
        rate = [abs(pressure_rate(p, joint.z_n, 0.0, VALVES[v](u, p, params), params)) / 1e5
                for v, u in (("physical", -5.0), ("physical", 5.0), ("thesis", 5.0))]
        cells.append(f"{g:g} bar g: " + " / ".join(f"{r:.1f}" for r in rate))
    out.append("pressure rate at z_n, 5 V [bar/s], physical venting / physical charging / thesis: "
          + "; ".join(cells))
    e = ant.standing_error(0.8, 0.3 * joint.m, params, joint)
    out.append(f"standing error (J23), +30 % link mass at 0.8 rad, model theta'': {1e3 * e:.1f} mrad")
    return out


def _row_normalised_cond(d: tuple) -> np.ndarray:
    """Condition numbers of 2x2 matrices (d11, d12, d21, d22) with each row scaled to unit norm."""
    m = np.moveaxis(np.array(np.broadcast_arrays(*d), dtype=float), 0, -1).reshape(-1, 2, 2)
    m = m / np.linalg.norm(m, axis=2, keepdims=True)
    return np.linalg.cond(m)


def _grid(step: float) -> tuple[np.ndarray, np.ndarray]:
    thetas = np.round(np.arange(-1.2, 1.2001, step), 10) + 0.0  # + 0.0: no -0.0
    return np.meshgrid(thetas, np.round(np.arange(0.2, 2.0001, step), 10))


def _static(th: np.ndarray, pb: np.ndarray, params: PMAParams, joint: ant.AntagonistParams) -> tuple:
    """Static pressures (J16) at rest, and whether one is below p0 or above ps."""
    p1, p2 = ant.flat_pressures(th, 0.0 * th, 0.0 * th, 2 * (params.p0 + pb * 1e5), params, joint)
    return p1, p2, (p1 < params.p0) | (p2 < params.p0), (p1 > params.ps) | (p2 > params.ps)


def feasibility_map(params: PMAParams, joint: ant.AntagonistParams) -> list[str]:
    """Where the static pressures (J16) lie in [p0, ps] over theta and p_bar ('.'; L: one below p0,
    H: one above ps), and the row-normalised cond(D_u) over the feasible points with each valve
    on its weaker side (the smaller |gain| of charging and venting), as lines of text."""
    out: list[str] = []
    th, pb = _grid(0.2)
    _, _, low, high = _static(th, pb, params, joint)
    out.append("static feasibility, p_bar [bar g] down, theta [rad] across:")
    out.append("           " + "".join(f"{t:6.1f}" for t in th[0]))
    for j in range(th.shape[0]):
        cells = ["L" if low[j, i] else "H" if high[j, i] else "." for i in range(th.shape[1])]
        out.append(f"  {pb[j, 0]:3.1f} bar  " + "".join(f"{c:>6}" for c in cells))
    for step in (0.2, 0.1, 0.05):
        th, pb = _grid(step)
        p1, p2, low, high = _static(th, pb, params, joint)
        ok = ~low & ~high
        cells = []
        for valve in ("thesis", "physical"):
            def weaker(p: np.ndarray, v: str = valve) -> np.ndarray:  # +1 where charging is the weaker side
                gain_in, gain_out = (np.abs(ant.valve_gain(side, p, params, v)) for side in (1.0, -1.0))
                return np.where(gain_in <= gain_out, 1.0, -1.0)

            sides = (weaker(p1), weaker(p2))
            d_u = ant.voltage_decoupling_matrix(th, p1, p2, sides, params, joint, valve)
            cond = _row_normalised_cond(d_u).reshape(th.shape)
            at = (np.abs(th - 0.8) < 1e-9) & (np.abs(pb - 0.4) < 1e-9)
            cells.append(f"{valve} {cond[ok].min():.1f} .. {cond[ok].max():.1f} "
                         f"(0.8 rad, 0.4 bar g: {cond[at].max():.1f})")
        out.append(f"cond(D_u), weaker valve sides, feasible points of a {step:g} rad x {step:g} bar grid: "
              + "; ".join(cells))
    return out


