"""The antagonistic joint's scenario catalogue, its training sampler, the runner's parameter steps,
friction laws and early ends, and the ``pma-gym antagonist`` report against the prototype's
targets (docs/model.md 11.6, 11.8)."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from baselines.antagonist import AntagonistFlatness
from pma_gym.antagonist_runs import BAR, Run, figures, plant_parameters, simulate
from pma_gym.model import antagonist as ant
from pma_gym.params import ATM, PMAParams
from pma_gym.references import Constant
from pma_gym.scenarios.antagonist import ANTAGONIST_RUNS, SAMPLER_RANGES, antagonist_run, sample_run

P, J = PMAParams(), ant.AntagonistParams()
FAMILIES = ("step", "sine", "mass", "supply-low", "supply-high", "temperature", "friction-rate",
            "friction-low", "friction-high", "cocon", "fast")


@pytest.fixture(scope="module")
def catalogue():
    runs = list(ANTAGONIST_RUNS.values())
    return runs, simulate(runs, AntagonistFlatness(P, J, "nominal"), P, J)


def test_catalogue_has_every_family_named_and_described():
    for family in FAMILIES:
        run = antagonist_run(f"antagonist-{family}")
        assert run.name == f"antagonist-{family}" and run.description
    with pytest.raises(ValueError, match="'antagonist-nope'.*antagonist-step"):
        antagonist_run("antagonist-nope")


def test_catalogue_runs_by_name_under_the_flatness_controller(catalogue):
    runs, trace = catalogue
    for i, run in enumerate(runs):
        f = figures(trace, i, P)
        assert f["end"] == math.inf, run.name  # no early end
        assert f["slack"] == 0, run.name
        assert f["p1"][0] >= 0 and f["p2"][0] >= 0, run.name  # never vented below ambient
    # the steps are unknown to the nominal controller: the angle error appears only after 2 s
    at = {r.name: i for i, r in enumerate(runs)}
    err = np.abs(trace.theta - trace.theta_ref)
    before, after = trace.t < 2.0, (trace.t > 2.0) & (trace.t < 4.0)
    for name in ("antagonist-mass", "antagonist-supply-high"):
        i = at[name]
        reference = at["antagonist-sine"] if name != "antagonist-mass" else None
        if reference is None:  # held angle: exact until the link changes
            assert err[before, i].max() < 1e-6 and err[after, i].max() > 1e-3
        else:  # as the plain sine until the supply changes, then off it
            assert np.array_equal(trace.theta[before, i], trace.theta[before, reference])
            assert err[after, i].max() > 2 * err[after, reference].max()


def test_steps_change_the_plant_at_their_times():
    runs = [antagonist_run("antagonist-supply-high"), antagonist_run("antagonist-temperature"),
            antagonist_run("antagonist-mass"), antagonist_run("antagonist-friction-high")]
    for t, ps, temp, m in ((1.0, 3 * ATM, 298.0, 0.15), (3.0, 5 * ATM, 318.0, 0.195),
                           (5.0, 3 * ATM, 298.0, 0.15)):
        par, jnt = plant_parameters(runs, t, P, J)
        assert np.allclose(np.broadcast_to(par.ps, 4), [ps, P.ps, P.ps, P.ps])
        assert np.allclose(np.broadcast_to(par.T, 4), [P.T, temp, P.T, P.T])
        assert np.allclose(np.broadcast_to(jnt.m, 4), [0.15, 0.15, m, 0.15])
        assert np.allclose(np.broadcast_to(jnt.J, 4)[2], m * 0.2**2 / 3)  # a uniform link's J moves with m
        # a batch of mixed friction laws: the viscous runs get thresholds that never stick
        assert np.allclose(np.broadcast_to(jnt.tau_thr, 4), [0, 0, 0, 1.0 * 0.012])


def test_a_karnopp_run_in_a_mixed_batch_is_the_run_alone():
    short = [dataclasses.replace(antagonist_run(n), duration=0.6) for n in
             ("antagonist-friction-high", "antagonist-sine")]
    ctrl = AntagonistFlatness(P, J, "nominal")
    both = simulate(short, ctrl, P, J)
    for i, run in enumerate(short):
        alone = simulate([run], ctrl, P, J)
        assert np.array_equal(both.theta[:, i], alone.theta[:, 0]), run.name
    high = J.with_changes(tau_thr=0.012)
    stuck = ant.joint_stuck(both.theta, both.omega, both.p1, both.p2, P, high, "karnopp")
    assert stuck[:, 0].any()  # the Karnopp run does stick at the sine's turning points


def test_a_run_leaving_the_branch_ends_early_and_is_held():
    run = Run("out", 2.0, Constant(0.0), Constant(0.8 * BAR))
    trace = simulate([run], lambda s, *a: (np.full_like(s[0], 5.0), np.full_like(s[0], -5.0)), P, J)
    lo, hi = ant.angle_range(P, J)
    end = trace.end[0]
    assert 0 < end < 2.0
    k = int(round(end / 1e-3))
    assert np.all((trace.theta[:, 0] >= lo) & (trace.theta[:, 0] <= hi))
    assert np.all(trace.theta[k - 1:, 0] == trace.theta[k - 1, 0])  # held from the last state inside
    assert np.all(trace.u1[k:, 0] == 0.0)
    assert figures(trace, 0, P)["end"] == pytest.approx(end)


@pytest.mark.parametrize("kw, match", [({"friction": "coulomb"}, "'coulomb'"),
                                       ({"params": {"mass": 1.0}}, r"\['mass'\]"),
                                       ({"steps": ((2.0, {}), (1.0, {}))}, "in order")])
def test_bad_run_is_named(kw, match):
    with pytest.raises(ValueError, match=match):
        Run("bad", 1.0, Constant(0.0), Constant(0.8 * BAR), **kw)


def test_sampler_draws_within_its_ranges_and_never_a_catalogue_run():
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 4.0 + 1e-9, 0.01)
    named = [r.theta(t)[0] for r in ANTAGONIST_RUNS.values() if r.duration >= 4.0]
    lo, hi = SAMPLER_RANGES["theta"]
    pb_lo, pb_hi = SAMPLER_RANGES["p_bar"]
    kinds = set()
    for _ in range(60):
        run = sample_run(rng)
        assert run.name not in ANTAGONIST_RUNS and run.duration == 4.0
        th = run.theta(t)[0]
        pb = run.p_bar(t)[0]
        assert th.min() >= lo - 1e-12 and th.max() <= hi + 1e-12
        assert pb.min() >= pb_lo - 1e-9 and pb.max() <= pb_hi + 1e-9
        assert not any(np.allclose(th[: len(x)], x) for x in named)
        for when, changes in run.steps:
            assert 0.5 <= when <= 3.5
            for name, value in changes.items():
                kinds.add(name)
                if name == "m":
                    assert 0.8 * J.m <= value <= 1.3 * J.m
                elif name in ("ps", "T"):
                    assert SAMPLER_RANGES[name][0] <= value <= SAMPLER_RANGES[name][1]
        # the static pressures its references need stay inside [p0, ps] at the lowest supply
        ps = min([P.ps] + [c["ps"] for _, c in run.steps if "ps" in c])
        p1, p2 = ant.flat_pressures(th, 0 * th, 0 * th, 2 * (P.p0 + pb), P, J)
        assert np.all(np.minimum(p1, p2) > P.p0) and np.all(np.maximum(p1, p2) < ps)
    assert kinds == {"m", "J", "ps", "T"}
    again = sample_run(np.random.default_rng(7))
    assert again == sample_run(np.random.default_rng(7))  # drawn from the generator alone
    with pytest.raises(ValueError, match="duration = 1"):
        sample_run(rng, duration=1)


def test_reproduction_command_writes_a_report_that_meets_the_targets(tmp_path):
    from pma_gym.apps.cli import main

    out = tmp_path / "rep"
    assert main(["antagonist", "--runs", "required", "--no-stiffness", "--out", str(out), "--dpi", "50"]) == 0
    text = (out / "report.md").read_text()
    assert (out / "fig_step.png").stat().st_size > 1000
    checks = text.split("## Checks", 1)[1]
    assert checks.count("| yes |") == 6 and "| NO |" not in checks

    def row(name: str) -> list[str]:
        line = next(x for x in text.splitlines() if x.startswith(f"| {name} | (a) |"))
        return [c.strip() for c in line.split("|")[1:-1]]

    rms, mx = (float(x) for x in row("step")[2].split(" / "))
    assert rms <= 0.05 and mx <= 0.15  # the targets of the reference runs, mrad
    assert float(row("sine")[2].split(" / ")[0]) <= 0.05
    assert float(re.search(r"y2 error ([0-9.]+) %", row("cocon")[8]).group(1)) <= 0.2
    assert float(re.search(r"within 1 mrad after ([0-9.]+) s", row("mass, measured")[8]).group(1)) <= 0.3
    assert abs(float(row("mass, model")[2].split(" / ")[0]) - 68.1) <= 0.681  # the prototype's -68.1 mrad
    with_rule = float(row("step 0.15 s")[2].split(" / ")[1])
    assert with_rule < float(row("step 0.15 s, no rule")[2].split(" / ")[1])
    assert "| prototype |" in text  # the targets are written beside the figures
