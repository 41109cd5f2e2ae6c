"""The step rules (pma_gym.envs.rules) against hand-computed values and the plant's own functions,
on numpy and compiled."""

from __future__ import annotations

import numpy as np
import pytest

from pma_gym.envs import rules
from pma_gym.envs.backend import stepper
from pma_gym.model import fast
from pma_gym.model.load import joint_angle, joint_angle_rate
from pma_gym.model.muscle import THESIS_LAW
from pma_gym.model.plant import Plant
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS

LENGTH_SCALE = PLANTS["length"].output_scale  # (0.065, 0.015, 0.02, 0.1, 1.0, 0.005)
WEIGHTS = (1.0, 1e-3, 1e-2, 0.0)  # error^2, effort, rate, |error|
BACKENDS = ["numpy"] + (["numba"] if fast.HAVE_NUMBA else [])


def _rules(backend: str, load: str = "vertical"):
    return stepper(load, "thesis", "rk4", backend).rules


@pytest.mark.parametrize("backend", BACKENDS)
def test_observation_scaling_and_bounds(backend: str) -> None:
    obs = _rules(backend).observation
    # p = 5e5 Pa -> (5e5 - 3e5)/2e5 = 1; y = 0.08 m -> (0.08 - 0.065)/0.015 = 1; ydot 0.01 -> 0.5;
    # error 0.001 -> 0.2; r0 = 0.065 -> 0; r1 0.02 -> 1; r2 -0.05 -> -0.5; r3 3 -> 3; u = -2.5 V -> -0.5
    got = obs(5e5, 0.08, 0.01, 0.001, 0.065, 0.02, -0.05, 3.0, -2.5, LENGTH_SCALE, 5.0)
    np.testing.assert_allclose(np.array(got, dtype=float), [1, 1, 0.5, 0.2, 0, 1, -0.5, 3, -0.5], atol=1e-12)
    # far out of range: clipped to the Box; NaN: 0
    got = obs(1e9, -1.0, np.nan, np.inf, 0.065, 0.0, 0.0, -np.inf, 0.0, LENGTH_SCALE, 5.0)
    np.testing.assert_array_equal(np.array(got, dtype=float), [10, -10, 0, 10, 0, 0, 0, -10, 0])


@pytest.mark.parametrize("backend", BACKENDS)
def test_reward_by_hand(backend: str) -> None:
    reward = _rules(backend).reward
    # e = 0.005 m (one error scale), U = 5 V (u_max), U_prev = 0: -(1 + 1e-3 + 1e-2)
    assert float(reward(0.005, 5.0, 0.0, False, 10, LENGTH_SCALE, 5.0, WEIGHTS, 1.0)) == pytest.approx(-1.011)
    # terminated with 10 control steps left and penalty 2: 20 more
    assert float(reward(0.005, 5.0, 0.0, True, 10, LENGTH_SCALE, 5.0, WEIGHTS, 2.0)) == pytest.approx(-21.011)
    assert float(reward(0.0, 0.0, 0.0, False, 1, LENGTH_SCALE, 5.0, WEIGHTS, 1.0)) == 0.0
    # the absolute-error term alone: e = -0.0005 m is 0.1 error scales, so -0.1 (its square, -0.01)
    only_abs = (0.0, 0.0, 0.0, 1.0)
    assert float(reward(-0.0005, 0.0, 0.0, False, 1, LENGTH_SCALE, 5.0, only_abs, 1.0)) == pytest.approx(-0.1)
    assert float(reward(-0.0005, 0.0, 0.0, False, 1, LENGTH_SCALE, 5.0, (1.0, 0, 0, 2.0), 1.0)) == \
        pytest.approx(-0.21)


def _after(backend, p, z, zdot, before, at_reset=False, k=5, n_steps=10, load="vertical"):
    fn = _rules(backend, load).after_transition
    table = fast.pack_params(PMAParams())[:, None]
    ref = (0.065, 0.0, 0.0, 0.0)
    if backend == "numba":
        return fn(p, z, zdot, *before, fast._par(table, 0), True, at_reset, k, n_steps, *ref, 1.0, 0.0,
                  LENGTH_SCALE, 5.0, WEIGHTS, 1.0)
    arr = [np.array([v], dtype=float) for v in (p, z, zdot, *before)]
    out = fn(*arr, fast.par_columns(table), np.array([True]), np.array([at_reset]), np.array([k]),
             np.array([n_steps]), *ref, 1.0, 0.0, LENGTH_SCALE, 5.0, WEIGHTS, 1.0)
    return tuple(np.asarray(v).item() for v in out[:-1]) + (out[-1],)


@pytest.mark.parametrize("backend", BACKENDS)
def test_flags_and_reset(backend: str) -> None:
    before = (2.0e5, 0.065, 0.0)
    # running: neither flag; at the last step: truncated
    out = _after(backend, 2.0e5, 0.066, 0.0, before)
    assert out[0] == 0 and not out[9] and not out[10]
    assert _after(backend, 2.0e5, 0.066, 0.0, before, k=10)[10]
    # past z_min: terminated with the penalty for the 10 - 5 + 1 steps left
    out = _after(backend, 2.0e5, 0.05, 0.0, before)
    assert rules.REASONS[out[0]] == "length_below_min" and out[9] and not out[10]
    assert out[8] < -6.0
    # a plant just reset keeps its reset state and gets reward 0, no flag, whatever the integrator did
    out = _after(backend, np.nan, 0.05, 1.0, before, at_reset=True, k=0)
    assert out[0] == 0 and out[2:4] == (2.0e5, 0.065) and out[8] == 0.0 and not (out[9] or out[10])


@pytest.mark.parametrize("backend", BACKENDS)
def test_stick_holds_the_load_and_reports_zero_velocity(backend: str) -> None:
    par = PMAParams()
    plant = Plant(load="vertical", friction="karnopp")
    z = 0.065
    p = float(plant.equilibrium_pressure(z, par))  # at rest at equilibrium: F_net = 0, stuck
    out = _after(backend, p, z, 1e-6, (p, z, 0.0))
    assert out[1] and out[4] == 0.0 and out[5] == 0.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_diverged_step_keeps_the_state_from_before(backend: str) -> None:
    out = _after(backend, np.nan, 0.066, np.inf, (2.1e5, 0.065, 0.01))
    assert rules.REASONS[out[0]] == "non_finite_state"
    assert (out[2], out[3], out[4]) == (2.1e5, 0.066, 0.01)
    assert all(np.isfinite(v) for v in out[2:9])
Z_MIN, Z0 = PMAParams().z_min, PMAParams().z0  # 0.052 m, 0.079 m
Z_UPPER = min(PMAParams().z_max, PMAParams().h / np.sqrt(3))  # min(0.143, 0.152 / sqrt(3)) = 0.0878 m


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("load, before, reason", [
    ("joint", (1.3e5, Z0 - 1e-4, 0.65), "joint_straight"),  # 0.15 ms from straight at 0.65 m/s
    ("joint", (2e5, Z_MIN + 1e-4, -0.5), "length_below_min"),
    ("vertical", (2e5, Z_MIN + 1e-4, -0.5), "length_below_min"),
    ("vertical", (4e5, Z_UPPER - 1e-4, 0.5), "length_above_max"),
    ("joint", (2e5, 0.065, 0.01), "non_finite_state"),  # 1.4 s from z0 at 0.01 m/s: no limit near
    ("vertical", (2e5, 0.065, -0.01), "non_finite_state"),
    ("joint", (2e5, Z0 - 1e-4, -0.65), "non_finite_state"),  # by z0, but moving away from it
])
def test_a_diverged_step_names_the_limit_it_ran_into(backend, load, before, reason) -> None:
    """A step that ends non-finite from a state next to a limit, moving toward it (a Runge-Kutta
    stage past it, where the load force is undefined), is that limit, not a non-finite state."""
    out = _after(backend, np.nan, np.nan, np.nan, before, load=load)
    assert rules.REASONS[out[0]] == reason
    assert out[2:5] == before and all(np.isfinite(v) for v in out[2:9])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("load, z, reason", [
    ("joint", Z0, "joint_straight"), ("joint", Z_MIN, "length_below_min"),
    ("vertical", Z_MIN, "length_below_min"), ("vertical", Z_UPPER, "length_above_max"),
])
def test_a_state_at_each_limit_names_it(backend, load, z, reason) -> None:
    with np.errstate(all="ignore"):  # at the limit the load force is undefined (by design)
        assert rules.REASONS[_after(backend, 2e5, z, 0.0, (2e5, 0.065, 0.0), load=load)[0]] == reason


@pytest.mark.parametrize("env_id", ["pma_gym/PMAJoint-v0", "pma_gym/PMALength-v0"])
def test_random_actions_end_at_a_named_limit_not_a_non_finite_state(env_id) -> None:
    """Random voltages drive the load into its limits; every end names the limit (the reported
    state is finite, so "non_finite_state" would be a mislabel)."""
    import gymnasium as gym

    env = gym.make(env_id)
    env.action_space.seed(0)
    reasons = []
    for episode in range(30):
        env.reset(seed=episode)
        while True:
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            if terminated or truncated:
                reasons.append(info.get("termination_reason", "truncated"))
                assert all(np.isfinite(info[k]) for k in ("p", "z", "zdot"))
                break
    assert "non_finite_state" not in reasons
    assert len([r for r in reasons if r != "truncated"]) >= 10  # the premise: the limits are hit


@pytest.mark.parametrize("backend", BACKENDS)
def test_step_rules_match_plant(backend: str) -> None:
    """The rules after the integrator (stick, zdot held, the plant's own acceleration, output)
    against the plant's and the load's functions, compiled and on numpy."""
    rng = np.random.default_rng(3)
    cols = [fast.pack_params(PMAParams(ms=m)) for m in rng.uniform(0.5, 1.5, 200)]
    table = np.stack(cols, axis=1)
    z = rng.uniform(0.055, 0.075, 200)
    p = rng.uniform(1.2e5, 4.5e5, 200)
    zdot = rng.choice([0.0, 5e-5, -0.01, 0.02], 200)
    step = stepper("joint", "thesis", "rk4", backend)
    plant = Plant(load="joint", friction="karnopp")
    no = np.zeros(1, dtype=bool)
    for i in range(200):
        par = PMAParams(**{n: table[j, i] for j, n in enumerate(fast.PAR_FIELDS[:19])})
        cols = fast.par_columns(table[:, i:i + 1])
        args = (p[i], z[i], zdot[i], p[i], z[i], zdot[i])
        if backend == "numba":
            out = step.rules.outcome(*args, fast._par(table, i), True, False)
        else:
            out = [v.item() for v in step.rules.outcome(*(np.array([a]) for a in args), cols, ~no, no)]
        code, stuck, _, _, v, acc, y, ydot = out
        assert code == 0
        assert stuck == bool(plant.stuck(p[i], z[i], zdot[i], par))
        assert v == (0.0 if stuck else zdot[i])
        assert acc == pytest.approx(float(plant.acceleration(p[i], z[i], v, par)), rel=1e-10, abs=1e-12)
        assert y == pytest.approx(float(joint_angle(z[i], par)), rel=1e-13)
        assert ydot == pytest.approx(float(joint_angle_rate(z[i], v, par)), rel=1e-13, abs=1e-300)


@pytest.mark.skipif(not fast.HAVE_NUMBA, reason="numba not installed")
def test_termination_codes_in_order_compiled() -> None:
    """As ``test_termination_codes_in_order``, on the compiled rules."""
    _termination_codes(stepper("joint", "thesis", "rk4", "numba").rules.outcome, compiled=True)


def test_termination_codes_in_order() -> None:
    """A finite length past the range names the cause (below z_min, joint straight at z0) before
    a non-finite state does; a diverged step keeps the state from before it."""
    _termination_codes(stepper("joint", "thesis", "rk4", "numpy").rules.outcome, compiled=False)


def _termination_codes(outcome, compiled: bool) -> None:
    table = fast.pack_params(PMAParams())[:, None]
    par = fast._par(table, 0) if compiled else fast.par_columns(table)

    def run(p, z, zdot=0.0, before=(2e5, 0.06, 0.0)):
        args = (p, z, zdot, *before)
        if compiled:
            return outcome(*args, par, True, False)
        with np.errstate(all="ignore"):  # past the range the load force is undefined (by design)
            out = outcome(*(np.array([v], dtype=float) for v in args), par, np.array([True]),
                          np.array([False]))
        return tuple(np.asarray(v).item() for v in out)

    z_min, z0 = PMAParams().z_min, PMAParams().z0
    assert rules.REASONS[run(2e5, z_min)[0]] == "length_below_min"
    assert rules.REASONS[run(2e5, z0)[0]] == "joint_straight"
    assert rules.REASONS[run(np.nan, 0.06)[0]] == "non_finite_state"
    assert rules.REASONS[run(np.nan, z0 + 0.001)[0]] == "joint_straight"  # a finite length names it
    out = run(np.nan, 0.06, np.inf, (2e5, 0.061, 0.01))
    assert out[2:5] == (2e5, 0.06, 0.01) and all(np.isfinite(out[5:]))


def test_rules_run_as_written_on_numpy() -> None:
    """A reader calls the rules directly: this module's ``reward`` and ``make_rules`` of a plant
    kind's own functions, here the hanging mass at rest at its equilibrium (stuck, zero output
    rate, y = z)."""
    # e = one error scale, U = u_max, U_prev = 0: -(1 + 1e-3 + 1e-2), as in test_reward_by_hand
    assert float(rules.reward(0.005, 5.0, 0.0, False, 10, LENGTH_SCALE, 5.0, WEIGHTS, 1.0)) == \
        pytest.approx(-1.011)
    kind, law = PLANTS["length"], THESIS_LAW
    step = rules.make_rules(np, load_force=kind.load_force, muscle_force=law.force, lengths=law.lengths,
                            output=kind.output, output_rate=kind.output_rate, straightens=kind.straightens)
    par, z = PMAParams(), 0.065
    p = float(Plant(load="vertical").equilibrium_pressure(z, par))
    code, stuck, _, _, zdot, zddot, y, ydot = step.outcome(p, z, 1e-6, p, z, 0.0, par, True, False)
    assert (code, bool(stuck), zdot, zddot, y, ydot) == (rules.RUNNING, True, 0.0, 0.0, z, 0.0)
