"""A plant kind defined in this file alone gets a numpy and a numba step (pma_gym.envs.backend):
a muscle pulling against a horizontal linear spring, checked backend against backend and
against scipy's ``solve_ivp`` on the same ODE."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pma_gym.envs.backend import stepper
from pma_gym.model import fast
from pma_gym.model.muscle import THESIS_LAW, elastic_force, muscle_force, pressure_rate
from pma_gym.model.valve import thesis_mass_flow
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS

K_S, Z_S = 500.0, 0.085  # spring rate [N/m] and the length at which the spring is slack [m]
DT = 1e-3
CONSTS = (DT, 1, PLANTS["length"].output_scale, 5.0, (1.0, 1e-3, 1e-2, 0.0), 1.0)


def spring_force(z, params):
    """The spring stretched as the muscle shortens pulls it back: F_load = K_S*(Z_S - z), N."""
    return K_S * (Z_S - z)


def spring_output(z, params):
    return z + 0.0 * params.ms


def spring_output_rate(z, zdot, params):
    return zdot + 0.0 * z


TOY = dataclasses.replace(PLANTS["length"], name="spring", env_id="test/Spring-v0", load=spring_force,
                          output=spring_output, output_rate=spring_output_rate, to_length=spring_output,
                          straightens=False)
BACKENDS = ["numpy"] + (["numba"] if fast.HAVE_NUMBA else [])


def _batch(n: int, seed: int):
    rng = np.random.default_rng(seed)
    table = np.stack([fast.pack_params(PMAParams(ms=m)) for m in rng.uniform(0.5, 1.5, n)], axis=1)
    p = rng.uniform(1.5e5, 4.0e5, n)
    z = rng.uniform(0.058, 0.08, n)
    zdot = rng.choice([0.0, 5e-5, -0.01, 0.02], n)
    u = rng.uniform(-5.0, 5.0, n)
    rest = slice(0, n // 4)  # at rest at the pressure that balances the spring, valve closed: stuck
    par = fast.par_columns(table[:, rest])
    p[rest] = THESIS_LAW.equilibrium_pressure(z[rest], spring_force(z[rest], par), par)
    zdot[rest], u[rest] = 0.0, 0.0
    karnopp = rng.random(n) < 0.7
    karnopp[rest] = True
    return table, p, z, zdot, u, karnopp


def _run_batch(backend: str, n: int = 64, steps: int = 20) -> list[tuple]:
    table, p, z, zdot, u, karnopp = _batch(n, 4)
    step = stepper(TOY, "thesis", "rk4", backend)
    no, k, n_steps = np.zeros(n, dtype=bool), np.ones(n, dtype=np.int64), np.full(n, 1000, dtype=np.int64)
    ref = np.tile(np.array([[0.065], [0.0], [0.0], [0.0]]), (1, n))
    outs = []
    for _ in range(steps):
        out = step.step(p.copy(), z.copy(), zdot.copy(), u, u, u, table, table, karnopp, no, k, n_steps, ref,
                        CONSTS)
        outs.append(tuple(np.array(v, copy=True) for v in out))
        p, z, zdot = out[2], out[3], out[4]
    return outs


@pytest.mark.skipif(not fast.HAVE_NUMBA, reason="numba not installed")
def test_toy_kind_batched_step_numba_equals_numpy() -> None:
    got, want = _run_batch("numba"), _run_batch("numpy")
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g[0], w[0])  # termination codes
        np.testing.assert_array_equal(g[1], w[1])  # stick
        for a, b in zip(g[2:9], w[2:9], strict=True):  # p, z, zdot, zddot, y, error, reward
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(g[-1], w[-1], rtol=1e-6, atol=1e-6)  # float32 observation
    assert (got[-1][1]).any() and not got[-1][1].all()  # both friction phases were met


@pytest.mark.parametrize("backend", BACKENDS)
def test_toy_kind_single_equals_plant_i_of_the_batch(backend: str) -> None:
    table, p, z, zdot, u, karnopp = _batch(8, 5)
    step = stepper(TOY, "thesis", "rk4", backend)
    no, k, n_steps = np.zeros(8, dtype=bool), np.ones(8, dtype=np.int64), np.full(8, 1000, dtype=np.int64)
    ref = np.tile(np.array([[0.065], [0.0], [0.0], [0.0]]), (1, 8))
    out = step.step(p.copy(), z.copy(), zdot.copy(), u, u, u, table, table, karnopp, no, k, n_steps, ref,
                    CONSTS)
    dt, substeps, scale, u_max, weights, penalty = CONSTS
    for i in range(8):
        col = np.ascontiguousarray(table[:, i:i + 1])
        one = step.single(p[i], z[i], zdot[i], u[i], u[i], u[i], col, col, dt, substeps, bool(karnopp[i]),
                          False, 1, 1000, 0.065, 0.0, 0.0, 0.0, scale, u_max, weights, penalty)
        assert one[0] == out[0][i] and one[1] == out[1][i]
        np.testing.assert_allclose(one[2:9], [v[i] for v in out[2:9]], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(one[-1], out[-1][i], rtol=1e-6, atol=1e-7)


def _by_hand(t, x, u, par):
    """The same plant written out: the model's pressure dynamics, valve and muscle force, the
    spring by hand; viscous friction (the ODE has no stick phase)."""
    p, z, zdot = x
    f_net = K_S * (Z_S - z) - muscle_force(p, z, par) - elastic_force(z, par)
    pdot = pressure_rate(p, z, zdot, thesis_mass_flow(u, p, par), par)
    return [pdot, zdot, (f_net - par.C * zdot) / par.ms]


@pytest.mark.parametrize("backend", BACKENDS)
def test_toy_kind_trajectory_matches_solve_ivp(backend: str) -> None:
    par = PMAParams()
    table = fast.pack_params(par)[:, None]
    z0 = 0.07  # from rest where the spring balances the muscle, filling slowly for 0.15 s: about 4 mm
    x0, u, steps = (float(THESIS_LAW.equilibrium_pressure(z0, spring_force(z0, par), par)), z0, 0.0), 0.3, 150
    sol = solve_ivp(_by_hand, (0.0, steps * DT), x0, args=(u, par), method="LSODA", rtol=1e-11, atol=1e-12,
                    t_eval=DT * np.arange(1, steps + 1))
    assert sol.success
    step = stepper(TOY, "thesis", "rk4", backend)
    one = np.ones(1)
    state = [np.array([v]) for v in x0]
    no = np.zeros(1, dtype=bool)
    got = []
    for j in range(steps):
        out = step.step(*state, u * one, 0 * one, u * one, table, table, no, no, np.array([j + 1]),
                        np.array([steps]), np.zeros((4, 1)), CONSTS)
        assert out[0][0] == 0  # the spring keeps the muscle inside its working range
        state = [out[2].copy(), out[3].copy(), out[4].copy()]
        got.append([v[0] for v in state])
    got = np.array(got)
    assert np.ptp(got[:, 1]) > 1e-3  # the premise: the muscle moves (by more than a millimetre)
    np.testing.assert_allclose(got[:, 0], sol.y[0], rtol=1e-6)
    np.testing.assert_allclose(got[:, 1], sol.y[1], rtol=1e-7)
    np.testing.assert_allclose(got[:, 2], sol.y[2], rtol=1e-4, atol=1e-6)
