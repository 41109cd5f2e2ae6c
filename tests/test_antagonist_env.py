"""The antagonistic-joint env: spaces, checker, single against batched, the thesis law refused, the
slack clamp, agreement with the model-loop runner under the flatness controller, errors, seeding."""

import dataclasses
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pma_gym  # noqa: F401 - registers the ids
from baselines.antagonist import AntagonistFlatness
from pma_gym.antagonist_runs import simulate
from pma_gym.envs.antagonist import PMAAntagonistEnv, PMAAntagonistVectorEnv
from pma_gym.model import fast
from pma_gym.params import PMAParams
from pma_gym.scenarios.antagonist import ANTAGONIST_RUNS, antagonist_run

P = PMAParams()
BAR = 1e5
ID = "pma_gym/PMAAntagonist-v0"


def test_check_env_passes_and_spaces():
    env = gym.make(ID, scenario="random", render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium advises a [-1, 1] action Box; this one is in volts
        check_env(env)
    assert isinstance(env.action_space, gym.spaces.Box) and env.action_space.shape == (2,)
    assert env.action_space.dtype == np.float32
    assert env.action_space.low.tolist() == [-5.0, -5.0] and env.action_space.high.tolist() == [5.0, 5.0]
    assert env.observation_space.shape == (12,)


def test_make_vec_gives_the_batched_env():
    envs = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", scenario="antagonist-sine")
    assert isinstance(envs.unwrapped, PMAAntagonistVectorEnv)
    assert envs.action_space.shape == (3, 2)


def test_single_and_batched_agree():
    """Env i of the batch (seed s + i) is the single env reset with seed s + i, action for action,
    through an autoreset (the second run is 0.05 s long, with a supply step at 0.02 s and a link
    mass step at 0.03 s, met again after each restart) and in a batch that mixes friction laws."""
    short = dataclasses.replace(antagonist_run("antagonist-cocon"), duration=0.05,
                                steps=((0.02, {"ps": 2.5e5}),), mass_time=0.03, mass_factor=1.2)
    scenarios = ["random", short, "antagonist-friction-high"]
    rng = np.random.default_rng(7)
    actions = rng.uniform(-6.0, 6.0, (80, 3, 2))  # beyond u_max too: clipped alike
    envs = PMAAntagonistVectorEnv(3, scenario=scenarios)
    obs, _ = envs.reset(seed=11)
    batch = [(obs, None, None, None)]
    for a in actions:
        o, r, te, tr, info = envs.step(a)
        batch.append((o, r, te, tr))
    for i, scen in enumerate(scenarios):
        env = PMAAntagonistEnv(scenario=scen)
        o, _ = env.reset(seed=11 + i)
        np.testing.assert_array_equal(o, batch[0][0][i])
        restart = False
        for k, a in enumerate(actions, start=1):
            if restart:  # next-step autoreset: the reset observation, reward 0, no end
                o, _ = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(a[i])
                if i == 1 and k == 35:  # both steps of the short run have happened
                    par, jnt = info["plant_params"]
                    assert float(par.ps) == 2.5e5 and float(jnt.m) == pytest.approx(1.2 * 0.15, rel=1e-12)
            restart = te or tr
            np.testing.assert_array_equal(o, batch[k][0][i])
            assert (r, te, tr) == (batch[k][1][i], batch[k][2][i], batch[k][3][i])
    assert any(b[3][1] for b in batch[1:])  # the short run did end and restart


def test_thesis_force_law_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="negative stiffness"):
        PMAAntagonistEnv(force_law="thesis")
    with pytest.raises(ValueError, match="negative stiffness"):
        PMAAntagonistVectorEnv(2, force_law="thesis")


def test_slack_tendon_is_clamped_and_flagged():
    """The thesis valve vents below ambient: from about the static balance at 0.8 rad and 0.6 bar g
    mean pressure, venting muscle 2 (stretched) makes its pull (p2 - p0) A(z2) + K z2 negative
    within a few steps, which the plant holds at zero; the flag and the acceleration are checked
    against the pull and the torque balance written out here."""
    env = PMAAntagonistEnv(scenario="antagonist-step", valve="thesis")
    jnt = ant_joint = env.engine.base_joint
    env.reset(options={"state": (0.8, 0.0, P.p0 + 1.058 * BAR, P.p0 + 0.142 * BAR)})
    seen = False
    for _ in range(10):
        _, _, term, _, info = env.step([0.0, -5.0])
        assert not term
        th, p1, p2 = info["theta"], info["p1"], info["p2"]
        z1, z2 = jnt.z_n - jnt.r * th, jnt.z_n + jnt.r * th
        pull1 = (p1 - P.p0) * (P.a10 * z1**2 - P.a8) + P.K * z1
        pull2 = (p2 - P.p0) * (P.a10 * z2**2 - P.a8) + P.K * z2
        assert info["slack"].tolist() == [pull1 < 0, pull2 < 0]
        if pull2 < 0:
            seen = True
            acc = (jnt.r * (pull1 - 0.0) - ant_joint.m * P.g * jnt.l_c * math.sin(th)
                   - jnt.b * info["omega"]) / jnt.J
            assert info["theta_dd"] == pytest.approx(acc, rel=1e-9)
    assert seen and p2 < P.p0


def _flatness_loop(envs: PMAAntagonistVectorEnv, steps: int, valve: str = "physical") -> np.ndarray:
    """The angles of the batched env under the oracle flatness controller with the exact state."""
    ctrl = AntagonistFlatness(valve=valve)
    _, info = envs.reset(seed=0)
    angles = [info["theta"]]
    for _ in range(steps):
        state = (info["theta"], info["omega"], info["p1"], info["p2"])
        u1, u2 = ctrl(state, info["theta_dd"], tuple(info["theta_ref"].T), tuple(info["sigma_ref"].T),
                      *info["plant_params"])
        _, _, term, _, info = envs.step(np.stack([u1, u2], axis=1))
        assert not term.any()
        angles.append(info["theta"])
    return np.array(angles)


def test_flatness_in_the_env_equals_the_model_loop_runner():
    """The env under the oracle controller gives the trajectory of ``antagonist_runs.simulate``
    (the independent model loop) on the same runs: the catalogue step cut to 0.6 s (its move) and
    the link-mass run with its steps moved to 0.1 and 0.2 s, so that the parameter steps fall inside."""
    step = dataclasses.replace(antagonist_run("antagonist-step"), duration=0.6)
    mass = antagonist_run("antagonist-mass")
    mass = dataclasses.replace(mass, duration=0.3, steps=((0.1, mass.steps[0][1]), (0.2, mass.steps[1][1])))
    runs = [step, mass]
    trace = simulate(runs, AntagonistFlatness())
    got = _flatness_loop(PMAAntagonistVectorEnv(2, scenario=runs), 300)
    np.testing.assert_allclose(got[:, 1], trace.theta[:301, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 0], trace.theta[:301, 0], rtol=0, atol=1e-12)
    assert np.max(np.abs(got[:, 0] - trace.theta_ref[:301, 0])) < 1.5e-4  # it tracks: max <= 0.15 mrad


@pytest.mark.skipif(not fast.HAVE_NUMBA, reason="numba is not installed")
def test_env_under_flatness_control_is_the_same_on_both_backends():
    """The step move, the link-mass run with its steps moved to 0.1 and 0.2 s, and a Karnopp run
    (a batch mixing friction laws) give the same trajectory on numba and numpy."""
    step = dataclasses.replace(antagonist_run("antagonist-step"), duration=0.6)
    mass = antagonist_run("antagonist-mass")
    mass = dataclasses.replace(mass, duration=0.6, steps=((0.1, mass.steps[0][1]), (0.2, mass.steps[1][1])))
    runs = [step, mass, dataclasses.replace(antagonist_run("antagonist-friction-high"), duration=0.6)]
    on = {b: _flatness_loop(PMAAntagonistVectorEnv(3, scenario=runs, backend=b), 600)
          for b in ("numba", "numpy")}
    np.testing.assert_allclose(on["numba"], on["numpy"], rtol=0, atol=1e-11)
    assert np.ptp(on["numpy"][:, 0]) > 0.5  # the step run moved


def test_thesis_valve_in_the_env_equals_the_model_loop_runner():
    run = dataclasses.replace(antagonist_run("antagonist-step"), duration=0.4)
    trace = simulate([run], AntagonistFlatness(valve="thesis"), valve="thesis")
    got = _flatness_loop(PMAAntagonistVectorEnv(1, scenario=run, valve="thesis"), 400, "thesis")
    np.testing.assert_allclose(got[:, 0], trace.theta[:, 0], rtol=0, atol=1e-12)


def test_observation_is_scaled_as_tabulated():
    """At the start of antagonist-cocon: at rest at 0.5 rad, sigma_d = 2 (p0 + 0.4 bar), no voltage."""
    env = PMAAntagonistEnv(scenario="antagonist-cocon")
    obs, info = env.reset(seed=0)
    hand = [(info["p1"] - 3e5) / 2e5, (info["p2"] - 3e5) / 2e5, 0.5 / 1.5, 0.0, 0.5 / 1.5, 0.0, 0.0, 0.0,
            (P.p0 + 0.4 * BAR - 3e5) / 2e5, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(obs, np.array(hand, dtype=np.float32), rtol=1e-6, atol=1e-7)
    assert obs.dtype == np.float32


def test_bad_inputs_give_clear_errors():
    with pytest.raises(ValueError, match="antagonist-step"):  # the valid names are listed
        PMAAntagonistEnv(scenario="antagonist-nope")
    with pytest.raises(ValueError, match="valve"):
        PMAAntagonistEnv(valve="magic")
    with pytest.raises(ValueError, match="friction"):
        PMAAntagonistEnv(friction="coulomb")
    with pytest.raises(ValueError, match="w_c"):
        PMAAntagonistEnv(weights=(1.0, -0.1, 0.0))
    with pytest.raises(ValueError, match="s_theta"):
        PMAAntagonistEnv(scales=(0.0, 1e4))
    env = PMAAntagonistEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0, 0.0])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="nan"):
        env.step([0.0, float("nan")])
    with pytest.raises(ValueError, match="shape"):
        env.step([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"speed": 1})
    with pytest.raises(ValueError, match="theta, omega, p1, p2"):
        env.reset(options={"state": (0.0, 0.0, -1.0, P.p0)})
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="num_envs"):
        PMAAntagonistVectorEnv(2, scenario=["random"] * 3)


def test_out_of_range_actions_are_clipped():
    a, b = PMAAntagonistEnv(), PMAAntagonistEnv()
    a.reset(seed=0)
    b.reset(seed=0)
    oa, *_ = a.step([9.0, -7.0])
    ob, *_ = b.step([5.0, -5.0])
    np.testing.assert_array_equal(oa, ob)
    assert oa[10] == 1.0 and oa[11] == -1.0  # the last voltages, u / u_max


def test_termination_outside_the_working_range():
    env = PMAAntagonistEnv()
    _, _ = env.reset(options={"state": (1.49, 20.0, P.p0 + 0.8 * BAR, P.p0 + 0.8 * BAR)})
    _, reward, term, trunc, info = env.step([0.0, 0.0])
    assert term and not trunc and info["termination_reason"] == "angle_range" and reward == -100.0


def test_truncation_at_the_run_end():
    run = dataclasses.replace(antagonist_run("antagonist-cocon"), duration=0.01)
    env = PMAAntagonistEnv(scenario=run)
    env.reset(seed=0)
    ends = [env.step([0.0, 0.0])[3] for _ in range(10)]
    assert ends == [False] * 9 + [True]


def test_reward_is_the_weighted_sum_of_squares():
    env = PMAAntagonistEnv(weights=(2.0, 0.5, 0.25), scales=(0.02, 3e4))
    env.reset(seed=0, options={"scenario": "antagonist-cocon"})
    _, r, _, _, info = env.step([1.0, -2.0])
    e_th = (info["theta"] - info["theta_ref"][0]) / 0.02
    e_sg = (info["p1"] + info["p2"] - info["sigma_ref"][0]) / 3e4
    assert r == pytest.approx(-(2.0 * e_th**2 + 0.5 * e_sg**2 + 0.25 * (0.2**2 + 0.4**2)), rel=1e-12)
    # sigma_d = 2 (p0 + p_bar_d): 0.4 bar g held at the start of the co-contraction run
    assert info["sigma_ref"][0] == pytest.approx(2 * (P.p0 + 0.4 * BAR), rel=1e-12)


def test_seeding_reproduces_and_random_differs_by_seed():
    def first_obs(seed):
        env = PMAAntagonistEnv(scenario="random")
        obs, _ = env.reset(seed=seed)
        return obs, env.step([0.5, -0.5])[0]

    a, b, c = first_obs(3), first_obs(3), first_obs(4)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_every_catalogue_run_starts_at_rest_on_its_reference():
    envs = PMAAntagonistVectorEnv(len(ANTAGONIST_RUNS), scenario=list(ANTAGONIST_RUNS))
    _, info = envs.reset(seed=0)
    np.testing.assert_array_equal(info["theta"], info["theta_ref"][:, 0])
    np.testing.assert_allclose(info["p1"] + info["p2"], info["sigma_ref"][:, 0], rtol=1e-12)
    assert not info["slack"].any()
    assert info["scenario"].tolist() == list(ANTAGONIST_RUNS)


def test_karnopp_friction_holds_a_small_net_torque():
    """At theta = 0 a 1000 Pa pressure difference gives r A(z_n) dp = 2.0e-3 N m by hand, below the
    torque threshold 6e-3 N m: with Karnopp friction the joint sticks (J9), viscous it turns."""
    p = P.p0 + 0.8 * BAR
    area = P.a10 * 0.125**2 - P.a8
    assert 0.012 * area * 1000.0 < 0.5 * 0.012
    moved = {}
    for law in ("karnopp", "viscous"):
        env = PMAAntagonistEnv(friction=law)
        env.reset(options={"state": (0.0, 0.0, p + 1000.0, p)})
        for _ in range(5):
            _, _, _, _, info = env.step([0.0, 0.0])
        moved[law] = info["theta"]
    assert moved["karnopp"] == 0.0 and moved["viscous"] > 1e-6
