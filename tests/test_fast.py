"""The optional numba kernels (pma_gym.model.fast) against the numpy model they are compiled from."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.flatness import FlatnessController
from pma_gym.envs import PMAJointEnv, PMALengthEnv
from pma_gym.model import fast
from pma_gym.model.load import LOADS, joint_angle, joint_angle_rate
from pma_gym.model.plant import Plant
from pma_gym.model.valve import VALVES
from pma_gym.params import PMAParams

numba = pytest.importorskip("numba")


def _batch(rng: np.random.Generator, n: int, load: str):
    """Random states inside the working range and random parameters, as a (N_PAR, n) table."""
    ms = rng.uniform(0.5, 1.5, n)
    ps = rng.uniform(2.5e5, 5.0e5, n)
    T = rng.uniform(288.0, 318.0, n)
    cols = [fast.pack_params(PMAParams(ms=m, ps=s, T=t)) for m, s, t in zip(ms, ps, T, strict=True)]
    table = np.stack(cols, axis=1)
    z = rng.uniform(0.055, 0.075 if load == "joint" else 0.085, n)
    p = rng.uniform(1.2e5, 4.5e5, n)
    zdot = rng.choice([0.0, 5e-5, -0.01, 0.02], n)
    u = rng.uniform(-5, 5, n)
    return table, p, z, zdot, u


@pytest.mark.parametrize("load", ["vertical", "joint"])
@pytest.mark.parametrize("valve", ["thesis", "physical"])
def test_compiled_model_functions_equal_numpy(load: str, valve: str) -> None:
    rng = np.random.default_rng(1)
    table, p, z, zdot, u = _batch(rng, 200, load)
    par = fast.par_columns(table)
    pairs = [(LOADS[load], (z, par)), (VALVES[valve], (u, p, par)), (joint_angle, (z, par)),
             (joint_angle_rate, (z, zdot, par))]
    for fn, args in pairs:
        compiled = fast.jit_model(fn)
        with np.errstate(invalid="ignore"):  # the joint angle is NaN past z0 (the vertical load's z range)
            want = fn(*args)
        got = [compiled(*(a[i] if isinstance(a, np.ndarray) else fast.ParTuple(*table[:, i]) for a in args))
               for i in range(len(z))]
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=0)


def test_model_functions_compile_as_written() -> None:
    """The compiled function is the model's own (no copy), and its callees resolve by their names."""
    from pma_gym.model import plant
    from pma_gym.model.friction import never_stuck

    compiled = fast.jit_model(plant.state_derivative)
    assert compiled.py_func is plant.state_derivative
    par = fast.ParTuple(*fast.pack_params(PMAParams()))
    # stuck: the length is held, only the pressure moves (thesis 4.30-4.33)
    pdot, v, acc = compiled(2e5, 0.07, 0.01, 1e-4, 3.0, True, par)
    assert (v, acc) == (0.0, 0.0) and pdot == plant.pressure_rate(2e5, 0.07, 0.0, 1e-4, PMAParams())
    assert fast.jit_model(never_stuck)(0.0, 0.0, par) is False  # a bool on one plant, as Karnopp's test


def test_primitives_on_one_plant_mean_numpy() -> None:
    """ops' primitives compiled for floats give numpy's answers, special values included (power's own
    special values: tests/test_fast_math.py)."""
    from pma_gym.model import ops

    @numba.njit
    def prims(c, x, lo, hi):
        return (ops.where(c, x, lo), ops.clip(x, lo, hi), ops.ones_like(x), ops.nan_to_num(x),
                ops.sqrt(x), ops.power(4.0, lo), ops.arccos(lo))

    big = np.finfo(float).max
    for x in (-np.inf, -2.0, -0.0, 0.25, 4.0, np.inf, np.nan):
        got = prims(True, x, -1.0, 1.0)
        with np.errstate(invalid="ignore"):
            want = (x, np.clip(x, -1.0, 1.0), 1.0, np.nan_to_num(x), np.sqrt(x), 0.25, np.pi)
        np.testing.assert_array_equal(got, want)
        assert prims(False, x, -1.0, 1.0)[0] == -1.0
    assert prims(True, np.inf, 0.0, 1.0)[3] == big and prims(True, -np.inf, 0.0, 1.0)[3] == -big


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
@pytest.mark.parametrize("substeps", [1, 3])
@pytest.mark.parametrize("load", ["vertical", "joint"])
@pytest.mark.parametrize("valve", ["thesis", "physical"])
def test_step_kernel_equals_plant_step(load: str, valve: str, integrator: str, substeps: int) -> None:
    rng = np.random.default_rng(2)
    table, p, z, zdot, u = _batch(rng, 300, load)
    karnopp = rng.random(300) < 0.7
    k = fast.kernels(load, valve, integrator)
    pk, zk, vk = p.copy(), z.copy(), zdot.copy()
    k.step_batch(pk, zk, vk, u, table, 1e-3, substeps, karnopp)
    par = fast.par_columns(table)

    def stick(zd, f, params):  # per-plant friction law, as the vector env uses it
        from pma_gym.model.friction import karnopp_stuck

        return karnopp_stuck(zd, f, params) & karnopp

    plant = Plant(load=load, valve=valve, friction=stick, integrator=integrator)
    want = plant.step(p, z, zdot, u, par, 1e-3, substeps)
    for got, ref in zip((pk, zk, vk), want, strict=True):
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)
    # the stick phase holds the length exactly (zdot = 0, z unchanged), in both
    held = karnopp & (zdot == 0.0) & np.array(plant.stuck(p, z, zdot, par))
    assert held.any() and np.all(zk[held] == z[held]) and np.all(vk[held] == 0.0)


@pytest.mark.parametrize("cls", [PMALengthEnv, PMAJointEnv])
def test_single_env_backends_agree(cls) -> None:
    runs = {}
    for backend in ("numba", "numpy"):
        env = cls(backend=backend, abs_error_weight=0.5)  # every reward term in play
        assert env.backend == backend
        ctrl = FlatnessController()
        obs, info = env.reset(seed=0)
        ctrl.reset(env)
        rows = []
        for _ in range(3500):  # across the parameter step at 3 s
            obs, r, term, trunc, info = env.step(ctrl.act(obs, info))
            rows.append((info["p"], info["z"], info["zdot"], r, float(info["stick"])))
            assert not term
        runs[backend] = np.array(rows)
    np.testing.assert_allclose(runs["numba"][:, :2], runs["numpy"][:, :2], rtol=1e-9)
    np.testing.assert_allclose(runs["numba"][:, 3], runs["numpy"][:, 3], rtol=1e-6, atol=1e-9)
    assert np.mean(runs["numba"][:, 4] == runs["numpy"][:, 4]) > 0.99  # stick decisions


def test_pack_params_round_trip() -> None:
    par = PMAParams(ms=0.8, ps=4.0e5, T=310.0)
    row = fast.pack_params(par)
    assert row.shape == (fast.N_PAR,)
    cols = fast.par_columns(row[:, None])
    for name in fast.PAR_FIELDS:
        assert cols._asdict()[name][0] == pytest.approx(float(getattr(par, name)), rel=1e-15)
