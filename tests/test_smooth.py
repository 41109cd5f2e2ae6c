"""The smooth-voltage action (``train.smooth``): the rate limit, dead band and low pass on hand-computed
values, and a plain agent trained with it replays through ``AgentPolicy`` the voltages it commanded
in training."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from train.smooth import SmoothRule, SmoothStep, smooth_step  # noqa: E402


def _step(period: float = 0.01, **cfg) -> SmoothStep:
    return SmoothStep(SmoothRule.from_config(cfg), 1, period)


def test_rate_limit_ramps_by_rate_and_stops_at_the_rail():
    s = _step(kind="rate", rate=0.3)
    got = [s.act([1.0])[0] for _ in range(5)]
    np.testing.assert_allclose(got, [0.3, 0.6, 0.9, 1.0, 1.0])  # clipped at +u_max
    np.testing.assert_allclose(s.act([-1.0]), [0.7])
    np.testing.assert_allclose(s.change, [0.3])


def test_dead_band_holds_the_command_and_rescales_beyond_it():
    s = _step(kind="rate", rate=0.1, dead_band=0.2)
    assert s.act([0.15])[0] == 0.0 and s.act([-0.2])[0] == 0.0
    np.testing.assert_allclose(s.act([0.6]), [0.1 * (0.6 - 0.2) / 0.8])  # 0.05
    np.testing.assert_allclose(s.act([-1.0]), [0.05 - 0.1])  # the full rate at |a| = 1


def test_slew_follows_the_target_within_the_rate_and_ignores_small_changes():
    s = _step(kind="slew", rate=0.25, dead_band=0.1)
    np.testing.assert_allclose([s.act([0.65])[0] for _ in range(4)], [0.25, 0.5, 0.65, 0.65])
    np.testing.assert_allclose(s.act([0.74]), [0.65])  # 0.09 from the command: inside the band
    np.testing.assert_allclose(s.act([0.8]), [0.8])  # 0.15 from it: follows, within the rate
    np.testing.assert_allclose(s.act([-1.0]), [0.55])


def test_lowpass_step_response_is_the_first_order_one():
    cutoff = math.log(2.0) / (2.0 * math.pi * 0.01)  # exp(-2 pi fc T) = 1/2 at T = 10 ms
    s = _step(kind="lowpass", cutoff=cutoff)
    np.testing.assert_allclose([s.act([1.0])[0] for _ in range(3)], [0.5, 0.75, 0.875])
    s = _step(kind="lowpass", cutoff=2.0)  # sampled 1 - exp(-t / tau), tau = 1 / (2 pi 2 Hz)
    got = [s.act([1.0])[0] for _ in range(50)]
    t = 0.01 * np.arange(1, 51)
    np.testing.assert_allclose(got, 1.0 - np.exp(-t * 2.0 * math.pi * 2.0), rtol=1e-12)


def test_charge_reset_and_the_absent_option():
    s = SmoothStep(SmoothRule.from_config({"kind": "rate", "rate": 0.5, "tv_weight": 0.2}), 2, 0.01)
    s.act([1.0, -0.4])
    np.testing.assert_allclose(s.charge, [0.2 * 0.5, 0.2 * 0.2])
    s.reset([False, True])
    np.testing.assert_allclose(s.v, [0.5, 0.0])
    assert smooth_step({"control_period": 0.01}) is None and smooth_step({"smooth": None}) is None


@pytest.mark.parametrize("cfg, word", [
    ({"kind": "ramp"}, "smooth.kind = 'ramp'"), ({"rate": 0.0}, "smooth.rate = 0.0"),
    ({"dead_band": 1.0}, "smooth.dead_band = 1.0"), ({"cutoff": -1}, "smooth.cutoff = -1"),
    ({"tv_weight": "x"}, "smooth.tv_weight = 'x'"), ({"gain": 1}, "unknown keys ['gain']"),
    ({"kind": "lowpass", "dead_band": 0.1}, "dead_band is for kinds 'rate' and 'slew'"),
])
def test_bad_settings_name_the_value(cfg, word):
    with pytest.raises(ValueError, match=word.replace("[", r"\[").replace("]", r"\]")):
        SmoothRule.from_config(cfg)


class _Still(gym.Env):
    """Reward 0, episodes of three steps; records the actions it is given."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))

    def __init__(self, got: list) -> None:
        self.got, self.k = got, 0

    def reset(self, *, seed=None, options=None):
        self.k = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        self.got.append(float(action[0]))
        self.k += 1
        return np.zeros(1, dtype=np.float32), 0.0, False, self.k == 3, {}


def test_vec_env_charges_the_change_in_rewards_and_episode_returns_and_restarts_at_zero():
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from train.smooth import SmoothVecEnv

    got: list = []
    venv = SmoothVecEnv(DummyVecEnv([lambda: Monitor(_Still(got))]),
                        {"smooth": {"kind": "rate", "rate": 0.5, "tv_weight": 2.0}, "control_period": 0.01})
    venv.reset()
    rewards = []
    for _ in range(4):
        _, r, done, info = venv.step(np.ones((1, 1), dtype=np.float32))
        rewards.append(float(r[0]))
        if done[0]:
            episode = info[0]["episode"]["r"]
    assert got == [0.5, 1.0, 1.0, 0.5]  # clipped at the rail, then 0 V again in the next episode
    np.testing.assert_allclose(rewards, [-1.0, -1.0, 0.0, -1.0])
    assert episode == pytest.approx(-2.0)


def _training_voltages(out, rule: dict, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The saved model on the training env stack (the smooth action under a frame stack of 2 and
    the saved statistics): the agent's actions and the commands the plant got, U / u_max."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize

    from train.norm import load_stats
    from train.smooth import SmoothVecEnv
    from train.wrappers import make_env

    commands = []

    class Record(gym.ActionWrapper):
        def action(self, act):
            commands.append(float(act[0]))
            return act

    stats = load_stats(out / "vecnormalize_best.json")
    venv = SmoothVecEnv(DummyVecEnv([lambda: Record(make_env("pma_gym/PMAJoint-v0", "thesis-8"))]),
                        {"smooth": rule, "control_period": 0.01})
    venv = VecNormalize(venv, training=False, norm_obs=True, norm_reward=False, clip_obs=stats.clip_obs,
                        epsilon=stats.epsilon)
    venv.obs_rms.mean, venv.obs_rms.var, venv.obs_rms.count = stats.obs_mean, stats.obs_var, stats.obs_count
    venv = VecFrameStack(venv, 2)
    model = PPO.load(str(out / "best_model.zip"), device="cpu")
    obs, acts = venv.reset(), []
    for _ in range(n):
        a, _ = model.predict(obs, deterministic=True)
        acts.append(float(np.clip(a[0, 0], -1, 1)))
        obs, _, done, _ = venv.step(a)
        if done[0]:  # a policy this crude may leave the range: compare up to there
            break
    return np.array(acts), np.array(commands)


def test_saved_agent_replays_its_training_voltages(tmp_path):
    from stable_baselines3 import PPO

    from pma_gym.rollout import rollout
    from train.agent import AgentPolicy
    from train.train import run_training

    rule = {"kind": "rate", "rate": 0.05, "dead_band": 0.1}
    over = {"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "eval_freq": 128, "frame_stack": 2,
            "eval_episodes": 1, "checkpoint_freq": 100000, "policy_kwargs": {"net_arch": [16, 16],
                                                                            "log_std_init": 0.0},
            "smooth": rule}
    out = run_training("ppo", "pma_gym/PMAJoint-v0", tmp_path / "a", timesteps=256, seed=1, overrides=over,
                       progress_bar=False)
    model = PPO.load(str(out / "best_model.zip"), device="cpu")
    with torch.no_grad():  # an untrained policy's output is near 0: make it move with the observation
        model.policy.action_net.weight *= 20.0
        model.policy.action_net.bias += 0.5  # and ramp the voltage up, so that the plant moves
    model.save(str(out / "best_model.zip"))
    n = 40
    acts, commands = _training_voltages(out, rule, n)
    v, want = 0.0, []  # the rule by hand: 0.05 per step at |a| = 1, nothing inside 0.1
    for a in acts:
        v = min(1.0, max(-1.0, v + 0.05 * math.copysign(max(abs(a) - 0.1, 0.0) / 0.9, a)))
        want.append(v)
    np.testing.assert_allclose(commands, want, atol=1e-6)
    assert len(commands) >= 10 and np.ptp(np.diff(commands)) > 0.005  # a varying ramp
    assert np.max(np.abs(np.diff(np.r_[0.0, commands]))) <= 0.05 + 1e-6
    traj = rollout(gym.make("pma_gym/PMAJoint-v0", scenario="thesis-8", dt=1e-3), AgentPolicy(out), seed=0)
    ours = traj.u[:-1][: 10 * len(commands)] / 5.0  # U of every 1 ms step, held over each 10 ms
    assert len(ours) > 10 * (len(commands) - 1)
    np.testing.assert_allclose(ours, np.repeat(commands, 10)[: len(ours)], atol=1e-6)


def test_warm_start_takes_the_trained_weights_and_statistics():
    from pathlib import Path

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from train.agent import AgentPolicy
    from train.config import build_algo_kwargs
    from train.warm_start import warm_start
    from train.wrappers import make_env

    folder = Path(__file__).resolve().parent.parent / "results" / "rl-benchmark" / "joint-ppo"
    trained = AgentPolicy(folder)
    venv = VecNormalize(DummyVecEnv([lambda: make_env("pma_gym/PMAJoint-v0", "thesis-8")]))
    kw = build_algo_kwargs({"policy_kwargs": trained.config["hyperparams"]["policy_kwargs"]})
    model = PPO("MlpPolicy", venv, device="cpu", seed=3, **kw)
    warm_start(model, venv, str(folder))
    want = trained.model.policy.state_dict()
    assert all(torch.equal(v, want[k]) for k, v in model.policy.state_dict().items())
    np.testing.assert_array_equal(venv.obs_rms.mean, trained.norm.obs_mean)
    assert venv.obs_rms.count == trained.norm.obs_count
