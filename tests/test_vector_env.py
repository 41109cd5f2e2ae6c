"""The batched vector env against N single envs, plus gymnasium vector-env checks.

The reference for every comparison is the single env itself (``PMALengthEnv``/``PMAJointEnv``,
checked against the model and the thesis in test_env.py / test_physics.py): env i of the batch must
give what a single env reset with seed ``s + i`` gives under the same actions, to 1e-12 relative
(bit for bit with the numba backend, which runs the same compiled kernel as the single env).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import pma_gym  # noqa: F401  (registers the ids)
from baselines.flatness import FlatnessController
from pma_gym.envs import PMAJointEnv, PMALengthEnv
from pma_gym.envs.vector import PMAJointVectorEnv, PMALengthVectorEnv, PMAVectorEnv
from pma_gym.model import fast
from pma_gym.references import Constant, Sinusoid
from pma_gym.scenarios import ParamStep, Scenario

BACKENDS = ["numba", "numpy"] if fast.HAVE_NUMBA else ["numpy"]
SINGLE = {"length": PMALengthEnv, "joint": PMAJointEnv}

# short scenarios whose parameters step early, so a few hundred steps cross the steps
_STEPS = (ParamStep(0.05, {"ms": 0.6}), ParamStep(0.1, {"ps": 4.0e5, "T": 310.0}),
          ParamStep(0.15, {"ms": 0.75, "F_thr": 0.3}))
SCENARIOS = {
    "length": [
        Scenario("len-steps", "length", Constant(0.062), 0.4, {"ms": 1.2}, _STEPS, 0.065, "karnopp"),
        Scenario("len-sine", "length", Sinusoid(0.062, 0.003, 6.0), 0.3, {}, (), 0.065, "viscous"),
        "random",
        "thesis-2",
    ],
    "joint": [
        Scenario("joint-steps", "joint", Constant(1.0), 0.4, {"ms": 0.7}, _STEPS, 0.065, "karnopp"),
        Scenario("joint-sine", "joint", Sinusoid(1.1, 0.1, 6.0), 0.3, {}, (), 0.065, "viscous"),
        "random",
        "thesis-13",
    ],
}
PHYSICS = ("t", "p", "z", "zdot", "zddot", "y", "u")  # bit for bit with the numba backend
TRACKING = ("error",)  # also depends on the reference: batched evaluation agrees to rounding


def _obs_close(a, b) -> bool:  # float32: one rounding step apart at most
    return np.allclose(a, b, rtol=1e-6, atol=1e-6)


RTOL = {"rtol": 1e-12}  # the tolerance of non-exact comparisons
SEEN: dict[str, bool] = {}


#: typical magnitudes: "relative" means relative to max(|value|, this) (values cross zero)
SCALE = {"t": 1.0, "p": 1e5, "z": 0.06, "zdot": 0.01, "zddot": 1.0, "y": 0.06, "error": 0.01, "u": 1.0}


def _close(a, b, exact: bool, scale: float = 1e-300) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if exact:
        return np.array_equal(a, b, equal_nan=True)
    return np.allclose(a, b, rtol=RTOL["rtol"], atol=RTOL["rtol"] * scale, equal_nan=True)


def _assert_row(single_info: dict, vinfo: dict, i: int, exact: bool) -> None:
    # a terminated step is recomputed by the single env in numpy (diverged state): to rounding
    exact = exact and "termination_reason" not in single_info
    for key in PHYSICS:
        a, b = single_info[key], vinfo[key][i]
        assert _close(a, b, exact, SCALE[key]), (key, a, b)
    for key in TRACKING:
        a, b = single_info[key], vinfo[key][i]
        assert _close(a, b, False, SCALE[key]), (key, a, b)
    assert bool(single_info["stick"]) == bool(vinfo["stick"][i])
    assert _close(single_info["ref"], vinfo["ref"][i], False)
    assert _close(single_info["ref_output"], vinfo["ref_output"][i], False)
    for name, value in single_info["params"].items():
        assert _close(value, vinfo["params"][name][i], True), name
    assert single_info["friction"] == vinfo["friction"][i]
    assert single_info["scenario"] == vinfo["scenario"][i]
    reason = vinfo.get("termination_reason", np.full(len(vinfo["t"]), None, dtype=object))[i]
    assert single_info.get("termination_reason") == reason


def _run_side_by_side(plant: str, backend: str, n_steps: int, policy: str, seed: int = 11, **kw) -> int:
    """Step a batch and N single envs with the same actions; returns how many episodes ended.

    ``SEEN`` records whether a stick phase and a parameter step happened during the run."""
    scen = SCENARIOS[plant]
    n = len(scen)
    venv = PMAVectorEnv(n, plant=plant, scenario=scen, backend=backend, **kw)
    singles = [SINGLE[plant](scenario=s, backend=backend, **kw) for s in scen]
    exact = backend == "numba"
    obs, vinfo = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=seed + i)
        assert _obs_close(o, obs[i])
        _assert_row(info, vinfo, i, exact)
    ctrl = FlatnessController(plant=plant)
    rng = np.random.default_rng(seed)
    pending = np.zeros(n, dtype=bool)
    ended = 0
    SEEN.update(stick=False, param_step=False)
    ms_before = vinfo["params"]["ms"].copy()
    for k in range(n_steps):
        if policy == "random":
            actions = rng.uniform(-0.6, 0.6, (n, 1)).astype(np.float32)
        else:  # the flatness controller on the batch, with noise, holds most episodes in range
            actions = (ctrl.act_batch(obs, vinfo) + rng.normal(0, 0.05, (n, 1))).astype(np.float32)
            if k % 97 < 20:
                actions[:] = 0.0  # stretches without input: Karnopp stick
        obs, rew, term, trunc, vinfo = venv.step(actions)
        SEEN["stick"] |= bool(vinfo["stick"].any())
        same_episode = vinfo["t"] > 0
        SEEN["param_step"] |= bool(np.any(same_episode & (vinfo["params"]["ms"] != ms_before)))
        ms_before = vinfo["params"]["ms"].copy()
        for i, env in enumerate(singles):
            if pending[i]:  # NEXT_STEP autoreset: this step is the reset
                o, info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(actions[i])
            assert _obs_close(o, obs[i]), (k, i, o, obs[i])
            assert _close(r, rew[i], False, 1.0), (k, i, r, rew[i])
            assert (te, tr) == (bool(term[i]), bool(trunc[i])), (k, i)
            _assert_row(info, vinfo, i, exact)
            pending[i] = te or tr
            ended += te or tr
    return ended


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("plant", ["length", "joint"])
def test_batch_equals_single_envs_under_control(plant: str, backend: str) -> None:
    ended = _run_side_by_side(plant, backend, 700, "flatness")
    assert ended >= 2  # the short scenarios truncate and autoreset inside the run
    assert SEEN["stick"] and SEEN["param_step"]  # Karnopp stick and parameter steps were crossed


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("plant", ["length", "joint"])
def test_batch_equals_single_envs_random_actions(plant: str, backend: str) -> None:
    ended = _run_side_by_side(plant, backend, 600, "random")
    assert ended >= 4  # random voltages leave the working range: terminations and autoresets


@pytest.mark.parametrize("backend", BACKENDS)
def test_batch_equals_single_envs_other_arguments(backend: str) -> None:
    """Physical valve, friction override, parameter overrides, a 2 ms step in two substeps."""
    kw = {"valve": "physical", "friction": "viscous", "params": {"C": 25.0}, "dt": 2e-3, "substeps": 2,
          "u_max": 4.0, "effort_weight": 0.01}
    assert _run_side_by_side("joint", backend, 300, "random", **kw) >= 4
    assert _run_side_by_side("length", backend, 300, "flatness", **kw) >= 2


def test_backends_agree() -> None:
    if not fast.HAVE_NUMBA:
        pytest.skip("numba not installed")
    runs = {}
    for backend in ("numba", "numpy"):
        env = PMAVectorEnv(3, plant="joint", scenario=SCENARIOS["joint"][:3], backend=backend)
        env.reset(seed=2)
        ctrl = FlatnessController()
        obs, info = env.reset(seed=2)
        rows = []
        for _ in range(300):
            obs, r, te, tr, info = env.step(ctrl.act_batch(obs, info))
            rows.append(np.concatenate([info["p"], info["z"], r]))
        runs[backend] = np.array(rows)
    np.testing.assert_allclose(runs["numba"], runs["numpy"], rtol=1e-9)


def test_make_vec_vector_entry_point() -> None:
    cases = (("pma_gym/PMAJoint-v0", PMAJointVectorEnv), ("pma_gym/PMALength-v0", PMALengthVectorEnv))
    for env_id, cls in cases:
        envs = gym.make_vec(env_id, num_envs=8, vectorization_mode="vector_entry_point", scenario="random")
        assert isinstance(envs, cls)
        assert envs.num_envs == 8
        assert envs.observation_space.shape == (8, 9) and envs.action_space.shape == (8, 1)
        assert envs.single_observation_space == envs.unwrapped.single_observation_space
        obs, info = envs.reset(seed=0)
        assert obs.dtype == np.float32 and obs in envs.observation_space
        obs, r, te, tr, info = envs.step(envs.action_space.sample())
        assert obs in envs.observation_space
        assert r.shape == te.shape == tr.shape == (8,) and r.dtype == np.float64 and te.dtype == bool
        for key in ("t", "p", "z", "zdot", "zddot", "y", "error", "stick", "u", "friction", "scenario"):
            assert info[key].shape[0] == 8 and info["_" + key].all()
        assert info["ref"].shape == (8, 4) and info["ref_output"].shape == (8, 4)
        assert set(info["params"]) >= {"ms", "ps", "T", "_ms"}
        envs.close()


def test_seeding_reproduces_and_differs() -> None:
    def run(seed):
        env = PMAVectorEnv(4, plant="joint", scenario="random")
        obs, info = env.reset(seed=seed)
        out = [obs]
        for k in range(50):
            obs, *_ = env.step(np.full((4, 1), 0.1 * np.sin(k), dtype=np.float32))
            out.append(obs)
        return np.array(out), info
    a, ia = run(5)
    b, ib = run(5)
    c, _ = run(6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    # env i is the single env seeded 5 + i; seed lists work too
    env = PMAVectorEnv(4, plant="joint", scenario="random")
    obs, info = env.reset(seed=[5, 6, 7, 8])
    assert np.array_equal(obs, a[0])
    for i in range(4):
        single_obs, _ = PMAJointEnv(scenario="random").reset(seed=5 + i)
        assert np.array_equal(single_obs, obs[i]) or np.allclose(single_obs, obs[i], rtol=1e-6)


def test_next_step_autoreset() -> None:
    env = PMAVectorEnv(2, plant="length", scenario="thesis-2")
    env.reset(seed=0)
    for _ in range(2000):  # full valve opening contracts env 0 past z_min
        obs, r, te, tr, info = env.step(np.array([[5.0], [0.0]], dtype=np.float32))
        if te[0]:
            break
    assert te[0] and not te[1] and info["termination_reason"][0] == "length_below_min"
    assert info["_termination_reason"].tolist() == [True, False]
    obs, r, te, tr, info = env.step(np.array([[5.0], [0.0]], dtype=np.float32))
    assert r[0] == 0.0 and not te[0] and not tr[0]  # the reset step
    assert info["t"][0] == 0.0 and info["u"][0] == 0.0 and info["t"][1] > 0
    single_obs, _ = PMALengthEnv(scenario="thesis-2").reset(seed=0)
    assert np.array_equal(obs[0], single_obs)


def test_same_step_autoreset_gives_final_obs() -> None:
    env = PMAVectorEnv(2, plant="length", scenario="thesis-2", autoreset_mode="same_step")
    assert env.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    env.reset(seed=0)
    single = PMALengthEnv(scenario="thesis-2")
    single.reset(seed=0)
    for _ in range(2000):
        a = np.array([[5.0], [0.0]], dtype=np.float32)
        obs, r, te, tr, info = env.step(a)
        so, sr, ste, _, sinfo = single.step(a[0])
        if te[0]:
            break
    assert ste and te[0]
    assert info["_final_obs"].tolist() == [True, False]
    np.testing.assert_allclose(info["final_obs"][0], so, rtol=1e-6)
    assert info["final_info"]["termination_reason"][0] == "length_below_min"
    assert info["final_info"]["_z"].tolist() == [True, False]
    assert info["t"][0] == 0.0  # the returned observation/info are the reset ones
    assert "termination_reason" not in info or not info["_termination_reason"][0]


def test_reset_mask_and_options() -> None:
    env = PMAVectorEnv(3, plant="joint", scenario="thesis-6")
    env.reset(seed=1, options={"scenario": ["thesis-6", "thesis-7", "thesis-8"]})
    assert env.get_attr("scenario")[1].name == "thesis-7"
    for _ in range(5):
        env.step(np.zeros((3, 1), dtype=np.float32))
    last, *_ = env.step(np.zeros((3, 1), dtype=np.float32))
    obs, info = env.reset(options={"reset_mask": np.array([False, True, False])})
    assert info["_t"].tolist() == [False, True, False] and info["t"][1] == 0.0
    assert np.array_equal(obs[[0, 2]], last[[0, 2]]) and not np.array_equal(obs[1], last[1])
    assert env._rows.k.tolist() == [6, 0, 6]
    obs, info = env.reset(options={"state": (2.0e5, 0.066, 0.0)})
    assert np.allclose(info["z"], 0.066)


def test_info_arrays_are_not_changed_by_later_steps() -> None:
    env = PMAVectorEnv(2, plant="joint", scenario="thesis-6")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros((2, 1)))
    kept = {k: info[k].copy() for k in ("p", "z", "u", "friction", "scenario")}
    with pytest.raises(ValueError):  # shared between steps, so read-only
        info["scenario"][0] = "other"
    env.reset(options={"reset_mask": np.array([True, False]), "scenario": ["thesis-8", "thesis-6"]})
    _, _, _, _, later = env.step(np.full((2, 1), 3.0))
    assert later["scenario"].tolist() == ["thesis-8", "thesis-6"]
    for key, val in kept.items():
        assert np.array_equal(info[key], val), key


@pytest.mark.parametrize(
    "kwargs",
    [{"num_envs": 0}, {"num_envs": 2.5}, {"plant": "knee"}, {"autoreset_mode": "sometimes"},
     {"backend": "gpu"}, {"scenario": ["thesis-2"]}, {"dt": -1.0}],
)
def test_bad_arguments(kwargs: dict) -> None:
    args = {"num_envs": 2, "plant": "length", **kwargs}
    with pytest.raises(ValueError):
        PMAVectorEnv(**args)


def test_bad_actions_and_order() -> None:
    env = PMAVectorEnv(2, plant="length")
    with pytest.raises(RuntimeError):
        env.step(np.zeros((2, 1)))
    env.reset(seed=0)
    for bad in (np.zeros((3, 1)), np.array([[np.nan], [0.0]])):
        with pytest.raises(ValueError, match="actions"):
            env.step(bad)
    with pytest.raises(ValueError, match="reset option"):
        env.reset(options={"colour": 1})
    obs, r, *_ = env.step(np.array([[99.0], [-99.0]]))  # clipped to u_max, like the single env
    assert env._rows.u.tolist() == [5.0, -5.0]


# ---------------------------------------------------------------- SB3 adapter
def _side_by_side(first, second, steps: int, bound: float, seed: int):
    """Step two SB3 vec envs with the same actions, uniform in +-``bound``; yields both results."""
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        a = rng.uniform(-bound, bound, (first.num_envs, 1)).astype(np.float32)
        yield first.step(a), second.step(a)


def test_sb3_adapter_matches_dummy_vec_env() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env

    from pma_gym.envs.sb3 import make_sb3_vec_env
    from train.wrappers import make_env

    n, env_id = 3, "pma_gym/PMAJoint-v0"
    ours = make_sb3_vec_env(env_id, n_envs=n, seed=4, scenario="random", control_period=0.01)
    ref = make_vec_env(lambda: make_env(env_id, "random", 0.01), n_envs=n, seed=4)
    assert ours.observation_space == ref.observation_space and ours.action_space == ref.action_space
    assert np.allclose(ours.reset(), ref.reset(), rtol=1e-6, atol=1e-6)
    episodes = 0
    for (o1, r1, d1, i1), (o2, r2, d2, i2) in _side_by_side(ours, ref, 400, 0.4, seed=0):
        assert np.allclose(o1, o2, rtol=1e-6, atol=1e-6) and np.allclose(r1, r2, rtol=1e-6)
        assert np.array_equal(d1, d2)
        for i in np.flatnonzero(d1):
            episodes += 1
            assert i1[i]["TimeLimit.truncated"] == i2[i]["TimeLimit.truncated"]
            final1, final2 = i1[i]["terminal_observation"], i2[i]["terminal_observation"]
            assert np.allclose(final1, final2, rtol=1e-6, atol=1e-6)
            assert i1[i]["episode"]["l"] == i2[i]["episode"]["l"]
            assert i1[i]["episode"]["r"] == pytest.approx(i2[i]["episode"]["r"], rel=1e-6)
    assert episodes >= 1


def test_sb3_adapter_gives_the_same_episodes_with_and_without_the_reset_rows_info() -> None:
    """Without ``info_keys`` the batched env builds no final_info beyond the termination reasons
    and merges no reset info; with them it does (the keys hold the new episode's values). What
    SB3 reads must not depend on it."""
    pytest.importorskip("stable_baselines3")
    from pma_gym.envs.sb3 import make_sb3_vec_env

    n, env_id = 4, "pma_gym/PMAJoint-v0"
    lean = make_sb3_vec_env(env_id, n_envs=n, seed=2, scenario="random", control_period=0.01)
    full = make_sb3_vec_env(env_id, n_envs=n, seed=2, scenario="random", control_period=0.01,
                            info_keys=("t",))
    assert np.array_equal(lean.reset(), full.reset())
    ended = 0
    for (o1, r1, d1, i1), (o2, r2, d2, i2) in _side_by_side(lean, full, 200, 1.0, seed=1):
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)
        for i in range(n):
            assert i2[i].pop("t") == (0.0 if d2[i] else full.last_info["t"][i])  # a reset row: t = 0
            assert i1[i].keys() == i2[i].keys()
            if d1[i]:
                ended += 1
                assert np.array_equal(i1[i].pop("terminal_observation"), i2[i].pop("terminal_observation"))
                assert i1[i]["episode"]["l"] == i2[i]["episode"]["l"]
                assert i1[i].get("termination_reason") == i2[i].get("termination_reason")
        if d1.any():
            assert "final_info" in full.last_info and "final_obs" in lean.last_info
    assert ended >= 10


def test_sb3_ppo_and_sac_learn_on_the_batch() -> None:
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecNormalize

    from pma_gym.envs.sb3 import make_sb3_vec_env

    torch.set_num_threads(1)
    venv = VecNormalize(make_sb3_vec_env("pma_gym/PMALength-v0", n_envs=8, seed=0, scenario="random",
                                         control_period=0.01))
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=2, seed=0, device="cpu")
    model.learn(2048)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) >= 1  # episodes ended and were logged (Monitor-style infos)
    sac_env = make_sb3_vec_env("pma_gym/PMAJoint-v0", n_envs=4, seed=1, control_period=0.01)
    sac = SAC("MlpPolicy", sac_env, learning_starts=64, batch_size=64, seed=0, device="cpu")
    sac.learn(256)
    assert sac.num_timesteps >= 256


def test_threads_give_the_same_numbers() -> None:
    """``threads=2`` steps each plant alone on numba's thread pool: bit for bit the serial run."""
    if not fast.HAVE_NUMBA:
        pytest.skip("numba not installed")
    runs = []
    for threads in (1, 2):
        env = PMAVectorEnv(8, plant="joint", scenario="random", backend="numba", threads=threads)
        obs, info = env.reset(seed=3)
        ctrl = FlatnessController()
        rows = []
        for _ in range(200):
            obs, r, te, tr, info = env.step(ctrl.act_batch(obs, info))
            rows.append(np.concatenate([info["p"], info["z"], r]))
        runs.append(np.array(rows))
    np.testing.assert_array_equal(runs[0], runs[1])
    with pytest.raises(ValueError, match="threads"):
        PMAVectorEnv(2, threads=0)
    with pytest.raises(ValueError, match="numba backend"):
        PMAVectorEnv(2, threads=2, backend="numpy")


def test_vector_env_names_a_nan_action_and_refuses_bad_seeds() -> None:
    """A NaN action is reported as not finite (not as a wrong shape); seeds are checked as the
    single env checks them (a float or a bool is refused, not cast)."""
    env = PMAVectorEnv(num_envs=3, plant="length")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions of envs \[1\] are not finite"):
        env.step(np.array([[0.0], [np.nan], [1.0]]))
    for bad in (1.5, True, -1):
        with pytest.raises(ValueError, match=rf"seed = {bad!r} is not allowed"):
            env.reset(seed=bad)


def test_make_vec_refuses_a_time_limit_it_would_ignore() -> None:
    with pytest.raises(ValueError, match="max_episode_steps = 5"):
        gym.make_vec("pma_gym/PMALength-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     max_episode_steps=5)


def test_plant_params_are_the_parameter_arrays_acting_now() -> None:
    env = PMAVectorEnv(2, plant="length", scenario=["thesis-1-0.5kg", "thesis-2"], backend="numpy",
                       autoreset_mode="same_step", dt=0.01, substeps=10)
    _, info = env.reset(seed=0)
    assert info["plant_params"].ms.tolist() == [0.5, 1.5] and info["_plant_params"].all()
    with pytest.raises(ValueError):  # shared between steps, so read-only
        info["plant_params"].ms[0] = 2.0
    for _ in range(300):  # thesis-2 sets ms = 1.0 at 3 s
        *_, info = env.step(np.zeros((2, 1)))
    assert info["t"][1] == pytest.approx(3.0) and info["plant_params"].ms.tolist() == [0.5, 1.0]
    for _ in range(2000):  # 5 V pulls the muscles out of range: the ended rows' final info keeps theirs
        *_, te, _, info = env.step(np.full((2, 1), 5.0))
        if te.any():
            break
    assert te.any()
    ended = [m for m, t in zip([0.5, 1.0], te, strict=True) if t]
    assert info["final_info"]["plant_params"].ms[te].tolist() == ended
    restarted = [m for m, t in zip([0.5, 1.5], te, strict=True) if t]  # the reset rows start at t = 0 again
    assert info["plant_params"].ms[te].tolist() == restarted
