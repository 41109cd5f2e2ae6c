"""Plant dynamics: equilibrium, direction of the input, stick-slip, and RK4 against solve_ivp."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pma_gym.model import Plant, muscle_force
from pma_gym.params import PMAParams

P = PMAParams()
Z0 = 0.065


def run(plant, u, n, params=P, z=Z0, dt=1e-3, substeps=1):
    p = plant.equilibrium_pressure(z, params)
    s = (p, z, 0.0)
    out = [s]
    for _ in range(n):
        s = plant.step(*s, u, params, dt, substeps)
        out.append(tuple(float(v) for v in s))
    return np.array(out)


@pytest.mark.parametrize("load", ["vertical", "joint"])
def test_equilibrium_with_zero_voltage_stays_put(load):
    traj = run(Plant(load, "thesis", "viscous"), 0.0, 2000, P.with_changes(ms=0.75))
    np.testing.assert_allclose(traj[:, 1], Z0, atol=1e-12)
    np.testing.assert_allclose(traj[:, 0], traj[0, 0], rtol=1e-12)


@pytest.mark.parametrize("friction", ["viscous", "karnopp"])
def test_positive_voltage_shortens_negative_elongates(friction):
    plant = Plant("vertical", "thesis", friction)
    up = run(plant, 0.02, 250)
    down = run(plant, -0.02, 250)
    assert up[-1, 0] > up[0, 0] and up[-1, 1] < Z0
    assert down[-1, 0] < down[0, 0] and down[-1, 1] > Z0


def test_stick_holds_until_force_threshold_exceeded():
    plant = Plant("vertical", "thesis", "karnopp")
    traj = run(plant, 0.01, 700)
    f_net = 9.81 - muscle_force(traj[:, 0], traj[:, 1], P) - 40 * traj[:, 1]
    below = np.abs(f_net) < P.F_thr
    first_exceed = int(np.argmax(~below))
    assert first_exceed > 5  # it does stick for a while
    # the length is held exactly while the net force is below the threshold ...
    np.testing.assert_array_equal(traj[: first_exceed + 1, 1], Z0)
    # ... and motion starts once it is exceeded
    assert traj[first_exceed + 5, 1] < Z0
    # the viscous plant moves at once
    visc = run(Plant("vertical", "thesis", "viscous"), 0.005, 5)
    assert visc[2, 1] < Z0


def test_rk4_agrees_with_solve_ivp_open_loop_viscous():
    plant = Plant("vertical", "thesis", "viscous")
    u, T = 0.002, 0.5
    traj = run(plant, u, 500)

    def rhs(t, y):
        return plant.derivative(y[0], y[1], y[2], u, P, False)

    ref = solve_ivp(rhs, (0, T), traj[0], method="DOP853", rtol=1e-12, atol=[1e-6, 1e-14, 1e-14],
                    t_eval=np.linspace(0, T, 501))
    assert ref.success
    assert traj[-1, 1] < Z0 - 5e-4  # the run really moves (open-loop unstable)
    # stated accuracy: 1e-6 relative on p and z, 1e-4 relative on zdot (RK4, 1 ms)
    np.testing.assert_allclose(traj[:, 0], ref.y[0], rtol=1e-6)
    np.testing.assert_allclose(traj[:, 1], ref.y[1], rtol=1e-6)
    np.testing.assert_allclose(traj[:, 2], ref.y[2], rtol=1e-4, atol=1e-8)


def test_substeps_converge():
    plant = Plant("vertical", "thesis", "viscous")
    a = run(plant, 0.01, 30, dt=1e-2, substeps=10)
    b = run(plant, 0.01, 300, dt=1e-3, substeps=1)[::10]
    np.testing.assert_allclose(a, b, rtol=1e-12)


def test_thesis_open_loop_step():
    """Thesis 4.4.2: U = 0.02 V from rest shortens the muscle and raises the pressure; the
    Karnopp plant keeps its length longer than the viscous one."""
    visc = run(Plant("vertical", "thesis", "viscous"), 0.02, 250)
    karn = run(Plant("vertical", "thesis", "karnopp"), 0.02, 250)
    for tr in (visc, karn):
        assert tr[-1, 1] < Z0 and tr[-1, 0] > tr[0, 0]
    first_move = [int(np.argmax(tr[:, 1] < Z0)) for tr in (visc, karn)]
    assert first_move[1] > first_move[0]
    assert karn[-1, 1] > visc[-1, 1]
    # the reference figures: 1 kg viscous passes 0.0594 m at 0.25 s, Karnopp 0.0649 m
    assert visc[250, 1] == pytest.approx(0.0594, abs=2e-4)
    assert karn[250, 1] == pytest.approx(0.0649, abs=2e-4)


def test_unknown_component_names_list_valid_ones():
    with pytest.raises(ValueError, match=r"friction 'coulomb'.*\['karnopp', 'viscous'\]"):
        Plant("vertical", "thesis", "coulomb")
    with pytest.raises(ValueError, match="valve.*physical"):
        Plant("vertical", "ideal", "viscous")
    with pytest.raises(ValueError, match="load.*joint"):
        Plant("horizontal", "thesis", "viscous")


def test_batched_step_equals_scalar_steps():
    plant = Plant("vertical", "thesis", "karnopp")
    masses = np.array([0.5, 1.0, 1.5])
    params = P.with_changes(ms=masses)
    z = np.full(3, Z0)
    p = plant.equilibrium_pressure(z, params)
    s = (p, z, np.zeros(3))
    u = np.array([0.01, -0.01, 0.02])
    for _ in range(200):
        s = plant.step(*s, u, params, 1e-3)
    for i, m in enumerate(masses):
        single = run(plant, float(u[i]), 200, P.with_changes(ms=float(m)))[-1]
        np.testing.assert_allclose([s[0][i], s[1][i], s[2][i]], single, rtol=1e-13, atol=1e-15)
