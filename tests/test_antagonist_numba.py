"""The antagonistic joint's numba step against its numpy step (``antagonist.step``); the env on both
backends under the flatness controller is in ``test_antagonist_env.py``."""

from __future__ import annotations

import numpy as np
import pytest

from pma_gym.envs.antagonist import PMAAntagonistEnv
from pma_gym.model import antagonist as ant
from pma_gym.model import fast, fast_antagonist
from pma_gym.params import PMAParams

pytestmark = pytest.mark.skipif(not fast.HAVE_NUMBA, reason="numba is not installed")

P = PMAParams()


@pytest.mark.parametrize("valve", ["physical", "thesis"])
def test_kernel_equals_numpy_step_over_a_batch(valve: str) -> None:
    """Six joints over 400 steps of 1 ms (two RK4 sub-steps each): plants 0-2 with Karnopp
    friction (plant 0 starts at rest at its static equilibrium with closed valves, so it sticks),
    plants 3-5 viscous (zero thresholds, as the engine mixes laws), plant 5 with muscle 2 below
    ambient pressure (a slack tendon); at step 200 the link mass, inertia and supply pressure step."""
    n = 6
    joint = ant.AntagonistParams(omega_thr=np.array([1e-2, 1e-2, 1e-2, 0, 0, 0]),
                                 tau_thr=np.array([0.02, 0.02, 0.02, 0, 0, 0]))
    theta = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.6])
    omega = np.array([0.0, 0.5, -1.0, 0.2, 0.0, 0.0])
    p1, p2 = ant.flat_pressures(theta, 0.0, 0.0, 2 * (P.p0 + 0.8e5), P, joint)
    p2 = np.where(np.arange(n) == 5, 0.7 * P.p0, p2)
    state = [theta, omega, p1, p2]
    kstate = [x.astype(float).copy() for x in state]
    kern = fast_antagonist.make_kernels(valve)
    phase = 1e-3 * np.arange(400)[:, None] + np.arange(n)
    volts = np.stack([0.4 * np.sin(8 * phase), -0.3 * np.cos(5 * phase)], axis=2)
    volts[:, 0] = 0.0  # plant 0: both valves closed
    params, stuck, slack = P, [], []
    for k in range(400):
        if k == 200:
            params = P.with_changes(ps=np.full(n, 4.5e5))
            joint = joint.with_changes(m=np.full(n, 0.2), J=np.full(n, 0.2 * 0.2**2 / 3))
        c, cj = fast_antagonist.param_tables(params, joint, n)
        stuck.append(ant.joint_stuck(*state, params, joint, "karnopp"))
        slack.append(ant.tendon_pulls(state[2], state[3], state[0], params, joint)[3])
        state = list(ant.step(*state, volts[k, :, 0], volts[k, :, 1], params, joint, valve, "karnopp",
                              substeps=2))
        kern.step_batch(*kstate, np.ascontiguousarray(volts[k]), c, cj, 1e-3, 2, True)
        for a, b in zip(kstate, state, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-12)
    stuck, slack = np.array(stuck), np.array(slack)
    assert stuck[:, 0].all() and not stuck[:, 3:].any()  # the closed-valve plant holds; no viscous one sticks
    assert slack[:, 5].any()
    assert np.all(np.isfinite(state))


def test_backend_argument_is_checked() -> None:
    with pytest.raises(ValueError, match="backend = 'gpu'.*auto"):
        PMAAntagonistEnv(backend="gpu")
    assert PMAAntagonistEnv().engine.backend == "numba"  # auto, numba installed
    assert PMAAntagonistEnv(backend="numpy").engine.backend == "numpy"
