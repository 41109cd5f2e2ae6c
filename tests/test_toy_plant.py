"""A plant is one module: a plant kind written in this file alone (a muscle pulling against a
horizontal linear spring instead of a weight) gets the single env (``check_env``), the batched env
on both backends and the flatness controller, with nothing of the package changed but the table
entry this test adds for the duration of each test."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from baselines.flatness import FlatnessController
from pma_gym.envs.base import PMAEnv
from pma_gym.envs.vector import PMAVectorEnv
from pma_gym.model import fast
from pma_gym.model.muscle import THESIS_LAW
from pma_gym.plants import PLANTS
from pma_gym.references import Sinusoid
from pma_gym.scenarios import Scenario

K_S, Z_S = 500.0, 0.085  # spring rate [N/m] and the length at which the spring is slack [m]


def spring_force(z, params):
    """The spring, stretched as the muscle shortens, pulls it back: F_load = K_S*(Z_S - z), N."""
    return K_S * (Z_S - z)


def spring_force_rate(z, zdot, params):
    """dF_load/dt = -K_S*z', which the flatness controller adds to its drift (its load is not constant)."""
    return -K_S * zdot


def length_output(z, params):
    return z + 0.0 * params.ms


def length_rate(z, zdot, params):
    return zdot + 0.0 * z


SPRING = dataclasses.replace(
    PLANTS["length"], name="spring", env_id="test/Spring-v0", load=spring_force, output=length_output,
    output_rate=length_rate, to_length=length_output, load_force_rate=spring_force_rate, straightens=False,
    output_key="z_spring", scene="spring",
)
BACKENDS = ["numpy"] + (["numba"] if fast.HAVE_NUMBA else [])


@pytest.fixture(autouse=True)
def spring_in_the_table(monkeypatch):
    """The table entry: the only thing a new plant adds outside its own module."""
    monkeypatch.setitem(PLANTS, "spring", SPRING)


def sine_scenario(duration: float = 2.0) -> Scenario:
    return Scenario("spring-sine", "spring", Sinusoid(0.065, 0.004, omega=2 * np.pi), duration=duration,
                    z_init=0.065)


@pytest.mark.filterwarnings("ignore:.*we recommend using a symmetric and normalized space:UserWarning")
@pytest.mark.filterwarnings("ignore:.*not having a spec:UserWarning")  # it is not registered
def test_check_env_passes_on_the_spring_plant():
    env = PMAEnv(plant=SPRING, scenario=sine_scenario(), backend="numpy")
    check_env(env, skip_render_check=True)
    _, info = env.reset(seed=0)
    p0 = info["p"]
    # at rest at z_init the muscle force balances the spring: the pressure is the spring's, not a weight's
    par = info["plant_params"]
    assert p0 == pytest.approx(float(THESIS_LAW.equilibrium_pressure(0.065, spring_force(0.065, par), par)),
                               rel=1e-12)
    assert info["z_spring"] == info["z"] == 0.065


@pytest.mark.parametrize("backend", BACKENDS)
def test_batched_env_steps_the_spring_plant_as_the_single_env(backend):
    n, steps = 3, 200
    vec = PMAVectorEnv(num_envs=n, plant=SPRING, scenario=sine_scenario(), backend=backend)
    one = PMAEnv(plant=SPRING, scenario=sine_scenario(), backend="numpy")
    rng = np.random.default_rng(1)
    u = rng.uniform(-2.0, 2.0, (steps, n)).astype(np.float32)
    obs_v, _ = vec.reset(seed=0)
    z_single = []
    for i in range(n):
        one.reset(seed=0)
        zs = []
        for k in range(steps):
            _, _, term, trunc, info = one.step(u[k, i:i + 1])
            zs.append(info["z"])
            assert not (term or trunc)
        z_single.append(zs)
    z_vec = []
    for k in range(steps):
        _, _, term, trunc, info = vec.step(u[k].reshape(n, 1))
        z_vec.append(np.array(info["z"]))
        assert not (term.any() or trunc.any())
    # numba and numpy round differently in the last digits; the same backend gives the same numbers
    rtol = 1e-12 if backend == "numpy" else 1e-9
    np.testing.assert_allclose(np.array(z_vec), np.array(z_single).T, rtol=rtol)
    assert np.ptp(np.array(z_vec)) > 1e-3  # the voltages moved the spring's length


def _flatness_rms(kind, backend: str) -> float:
    """RMS error from 0.5 s of the oracle flatness controller on the sine, viscous friction (no
    stick at the reversals, which would hold the length for a few steps whatever the controller)."""
    env = PMAVectorEnv(num_envs=2, plant=kind, scenario=sine_scenario(), backend=backend, friction="viscous")
    ctrl = FlatnessController(plant="spring", knowledge="oracle")
    ctrl.reset(env)
    obs, info = env.reset(seed=0)
    errors = []
    for _ in range(2000):
        obs, _, term, _, info = env.step(ctrl.act_batch(obs, info))
        assert not term.any()
        errors.append(np.asarray(info["error"]))
    return float(np.sqrt(np.mean(np.array(errors)[500:] ** 2)))


@pytest.mark.parametrize("backend", BACKENDS)
def test_flatness_controller_tracks_a_sine_on_the_spring_plant(backend, monkeypatch):
    """Exact linearisation with the spring's rate in the drift: the error dynamics are the three
    poles at -25/s and a start on the reference stays on it, up to the 1 ms hold of the voltage.
    Told a constant load instead (no rate), the drift misses K_S*z'/ms, up to 13 N/(kg s) at this
    sine, and the error is hundreds of times larger."""
    rms = _flatness_rms(SPRING, backend)
    assert rms < 2e-6  # m, against a 4 mm amplitude
    constant = dataclasses.replace(SPRING, load_force_rate=None)
    monkeypatch.setitem(PLANTS, "spring", constant)
    assert _flatness_rms(constant, backend) > 100 * rms
