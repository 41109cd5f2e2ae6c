"""The Gymnasium envs: checker, seeding, spaces, info, termination, truncation, rendering."""

import dataclasses
from contextlib import nullcontext

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pma_gym  # noqa: F401  (registers the ids)
from pma_gym.envs import PMAEnv
from pma_gym.plants import PLANTS
from pma_gym.scenarios import Constant, Scenario, get_scenario

IDS = ["pma_gym/PMALength-v0", "pma_gym/PMAJoint-v0"]
INFO_KEYS = {"p", "z", "zdot", "zddot", "ref", "params", "stick", "u", "t"}


# the action space is the valve voltage in volts, not [-1, 1]: only that advice is expected
@pytest.mark.filterwarnings("ignore:.*we recommend using a symmetric and normalized space:UserWarning")
# check_env renders in every mode, "human" too: without a display the env says that it opens no window
@pytest.mark.filterwarnings("ignore:.*opens no window:UserWarning")
@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("friction", ["karnopp", "viscous"])
def test_check_env(env_id, friction):
    env = gym.make(env_id, friction=friction, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", IDS)
def test_info_keys_and_units(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    keys = INFO_KEYS | ({"alpha"} if "Joint" in env_id else set())
    assert keys <= set(info)
    assert info["z"] == pytest.approx(0.065) and info["zdot"] == 0.0 and info["t"] == 0.0
    assert len(info["ref"]) == 4
    obs, r, term, trunc, info = env.step(np.array([0.01], dtype=np.float32))
    assert keys <= set(info) and info["t"] == pytest.approx(1e-3) and info["u"] == pytest.approx(0.01)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)


def test_joint_reference_mapped_to_length():
    env = gym.make("pma_gym/PMAJoint-v0", scenario="thesis-6")
    _, info = env.reset(seed=0)
    # alpha_d = 0.9 rad -> z_d = L (cos(0.45) - 1) + z0 (docs/model.md 1.3, eq. 4.43)
    assert info["ref"][0] == pytest.approx(0.1 * (np.cos(0.45) - 1) + 0.079)
    assert info["ref_output"][0] == pytest.approx(0.9)
    assert info["alpha"] == pytest.approx(2 * np.arccos(1 - 0.014 / 0.1))


def _trajectory(env, seed, n=300):
    env.reset(seed=seed)
    rng = np.random.default_rng(123)
    out = []
    for _ in range(n):
        obs, r, term, trunc, info = env.step(rng.uniform(-0.05, 0.05, 1))
        out.append(np.r_[obs, r])
        if term or trunc:
            break
    return np.array(out)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_trajectory_other_seed_differs(env_id):
    env = gym.make(env_id, scenario="random")
    a, b, c = _trajectory(env, 7), _trajectory(env, 7), _trajectory(env, 8)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_actions_clipped_and_non_finite_rejected():
    env = gym.make("pma_gym/PMALength-v0", u_max=2.0)
    env.reset(seed=0)
    *_, info = env.step(np.array([7.0]))
    assert info["u"] == 2.0
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array([bad]))


def test_truncation_at_scenario_end_at_equilibrium():
    # at the static equilibrium with U = 0 the viscous plant stays put for the whole 9 s
    sc = Scenario("still", "length", Constant(0.065), duration=9.0, friction="viscous")
    env = gym.make("pma_gym/PMALength-v0", scenario=sc)
    env.reset(seed=0)
    steps, term, trunc = 0, False, False
    while not (term or trunc):
        obs, r, term, trunc, info = env.step(np.zeros(1))
        steps += 1
    assert trunc and not term and steps == 9000
    assert info["z"] == pytest.approx(0.065, abs=1e-9)


def test_mass_schedule_applied_at_3_and_6_s():
    env = gym.make("pma_gym/PMALength-v0", scenario="thesis-2", dt=0.01, substeps=10)
    env.reset(seed=0)
    masses = {}
    for _ in range(650):
        *_, term, trunc, info = env.step(np.zeros(1))
        masses[round(info["t"], 2)] = info["params"]["ms"]
        if term:  # open loop the lighter load is pulled up and out of range; that is fine here
            break
    assert masses[0.01] == masses[2.99] == 1.5 and masses[3.0] == 1.0


@pytest.mark.parametrize("u, reason", [(0.3, "length_below_min"), (-0.3, "length_above_max")])
def test_termination_leaving_working_range(u, reason):
    env = gym.make("pma_gym/PMALength-v0", friction="viscous", scenario="thesis-1-1.0kg")
    env.reset(seed=0)
    for _ in range(5000):
        obs, r, term, trunc, info = env.step(np.array([u]))
        assert np.all(np.isfinite(obs))
        if term:
            break
    assert term and info["termination_reason"] == reason
    assert r < -100  # the termination penalty makes leaving expensive


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_joint_terminates_when_straightened():
    env = gym.make("pma_gym/PMAJoint-v0", friction="viscous")
    env.reset(seed=0)
    for _ in range(5000):
        obs, r, term, trunc, info = env.step(np.array([-0.5]))
        assert np.all(np.isfinite(obs))
        if term:
            break
    # the joint lands at z >= z0, or a Runge-Kutta stage crosses z0, where Fext is undefined: both
    # are the joint straightening
    assert term and info["termination_reason"] == "joint_straight"


def test_reset_options_scenario_and_state():
    env = gym.make("pma_gym/PMALength-v0")
    sc = Scenario("mine", "length", Constant(0.07), duration=1.0, z_init=0.07)
    _, info = env.reset(seed=0, options={"scenario": sc})
    assert info["z"] == pytest.approx(0.07) and info["scenario"] == "mine"
    _, info = env.reset(seed=0, options={"state": (2.0e5, 0.066, 0.0)})
    assert info["p"] == 2.0e5 and info["z"] == 0.066
    with pytest.raises(ValueError, match="scenario.*length"):
        env.reset(options={"scenario": "thesis-6"})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"mass": 1.0})


def test_render_rgb_array_shows_something():
    for env_id in IDS:
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=0)
        img = env.render()
        assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
        assert img.std() > 5  # not a blank canvas
        env.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [({"dt": 0.0}, "dt"), ({"substeps": 0}, "substeps"), ({"u_max": -1.0}, "u_max"),
     ({"friction": "coulomb"}, "karnopp"), ({"scenario": "thesis-99"}, "valid names"),
     ({"render_mode": "ascii"}, "render_mode"), ({"valve": "ideal"}, "valve")],
)
def test_bad_arguments(kwargs, match):
    # gym.make warns about an unknown render_mode before the env refuses it
    bad_mode = "render_mode" in kwargs
    warns = pytest.warns(UserWarning, match="render_mode='ascii'") if bad_mode else nullcontext()
    with warns, pytest.raises(ValueError, match=match):
        gym.make("pma_gym/PMALength-v0", **kwargs)


def test_reference_cache_stays_bounded_over_a_long_episode():
    """The reference is evaluated a chunk of steps at a time and only the current chunk is kept:
    memory does not grow with the episode (at dt = 1e-5 s a 9 s scenario has 900,000 steps)."""
    env = gym.make("pma_gym/PMALength-v0", dt=1e-5).unwrapped
    env.reset(seed=0)
    size = env._rows.CHUNK
    for _ in range(3 * size + 7):
        env.step(np.zeros(1, dtype=np.float32))
    lo, hi, rows, _ = env._ref_chunk
    assert (lo, hi) == (3 * size, 4 * size) and len(rows) == size


# a plant kind made here, not in pma_gym.plants.PLANTS: the length plant with its output centred at
# 0.07 m over 0.01 m and reported as "y_toy" (it keeps the name "length": scenarios name their kind)
TOY = dataclasses.replace(PLANTS["length"], env_id="test/Toy-v0", output_key="y_toy",
                          output_scale=(0.07, 0.01, 0.02, 0.1, 1.0, 0.005))


class ToyEnv(PMAEnv):
    kind = TOY


@pytest.mark.filterwarnings("ignore:.*we recommend using a symmetric and normalized space:UserWarning")
@pytest.mark.filterwarnings("ignore:.*not having a spec:UserWarning")  # it is not registered
def test_an_env_of_a_plant_kind_defined_in_a_test():
    env = ToyEnv(backend="numpy")
    check_env(env)
    assert env.kind is TOY and ToyEnv.plant_kind == "length"
    obs, info = env.reset(seed=0)
    z = info["z"]
    assert info["y_toy"] == z and obs[1] == np.float32((z - 0.07) / 0.01)  # the kind's own scale
    other = PMAEnv(plant=TOY, backend="numpy")
    assert other.kind is TOY and np.array_equal(other.reset(seed=0)[0], obs)


def test_plant_params_is_the_params_object_acting_now():
    env = gym.make("pma_gym/PMALength-v0", scenario="thesis-2", dt=0.01, substeps=10)
    _, info = env.reset(seed=0)
    assert info["plant_params"] is env.unwrapped.params and info["plant_params"].ms == 1.5
    for _ in range(300):  # thesis-2 sets ms = 1.0 at 3 s
        *_, info = env.step(np.zeros(1))
    assert info["t"] == pytest.approx(3.0) and info["plant_params"].ms == 1.0 == info["params"]["ms"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        info["plant_params"].ms = 2.0


def test_reference_follows_the_scenario_of_each_reset():
    """The reference kept for the time grid is that of the current episode: after a reset to
    another scenario (or back) the info's reference is that scenario's own at the step's time."""
    env = gym.make("pma_gym/PMAJoint-v0", scenario="thesis-13").unwrapped
    for name in ("thesis-13", "thesis-8", "thesis-8", "thesis-13"):
        env.reset(seed=0, options={"scenario": name})
        want = get_scenario(name, "joint").reference
        for _ in range(100):  # within the first chunk of the time grid
            _, _, term, _, info = env.step(np.zeros(1, dtype=np.float32))
            assert info["ref_output"] == tuple(float(v) for v in want(info["t"]))
            if term:
                break
