"""The antagonistic joint's integrator step compiled with numba from the model's own functions.

``make_kernels(valve)`` builds ``step_batch``, the step of N joints in place, as a closure over
``antagonist.state_derivative``, ``antagonist.net_torque``, ``friction.below_thresholds`` and the
valve, compiled as they are written (``fast.jit_model``): each sub-step mirrors ``antagonist.step`` with
``rk4_step`` operation for operation (the Karnopp mode decided at the start of each sub-step and
held through it), so nothing of the physics is written twice. Parameters come as two tables,
``(fast.N_PAR, N)`` of the muscles' ``PMAParams`` and ``(N_JOINT, N)`` of the pair's
``AntagonistParams`` (``param_tables``); plant ``i`` uses column ``i``. Compiled once per valve,
cached on disk under the source hash of what it inlines.
"""

from __future__ import annotations

import types
from collections import namedtuple
from typing import Any

import numpy as np

from pma_gym.model import antagonist as ant
from pma_gym.model import fast
from pma_gym.model.friction import below_thresholds
from pma_gym.model.valve import VALVES
from pma_gym.params import PMAParams

JOINT_FIELDS = ant.JOINT_FIELDS
N_JOINT = len(JOINT_FIELDS)
JointTuple = namedtuple("JointTuple", JOINT_FIELDS)  # type: ignore[misc]
"""Stand-in for ``AntagonistParams`` inside compiled code: same attribute names, floats."""


def param_tables(params: PMAParams, joint: ant.AntagonistParams, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The packed ``(fast.N_PAR, n)`` and ``(N_JOINT, n)`` tables of a batch's parameters (scalar or
    (n,) fields, derived constants included)."""
    c = np.empty((fast.N_PAR, n))
    for j, name in enumerate(fast.PAR_FIELDS):
        c[j] = np.broadcast_to(getattr(params, name), (n,))
    cj = np.empty((N_JOINT, n))
    for j, name in enumerate(JOINT_FIELDS):
        cj[j] = np.broadcast_to(getattr(joint, name), (n,))
    return c, cj


if fast.HAVE_NUMBA:
    import numba

    @numba.njit(cache=True, nogil=True)
    def _joint(c, i):  # JointTuple from column i of the (N_JOINT, N) table
        return JointTuple(c[0, i], c[1, i], c[2, i], c[3, i], c[4, i], c[5, i], c[6, i], c[7, i])

    _KERNELS: dict[str, types.SimpleNamespace] = {}

    def make_kernels(valve: str) -> types.SimpleNamespace:
        """``step_batch(theta, omega, p1, p2, u, c, cj, dt, substeps, karnopp)``: ``antagonist.step``
        of N joints in place, voltages ``u`` (N, 2), tables ``c``, ``cj`` (``param_tables``),
        ``karnopp`` the joint's friction law (False: viscous only)."""
        if valve not in _KERNELS:
            _KERNELS[valve] = _build(VALVES[valve])
        return _KERNELS[valve]

    def _build(mass_flow: Any) -> types.SimpleNamespace:
        derivative_, net_torque = fast.jit_model(ant.state_derivative), fast.jit_model(ant.net_torque)
        flow, below = fast.jit_model(mass_flow), fast.jit_model(below_thresholds)
        tag = fast.source_hash(ant.step, mass_flow, make_kernels, _build)
        inline = fast.jit_closure(tag, inline=True)

        @inline
        def derivative(th, om, q1, q2, u1, u2, par, jnt, s):  # antagonist.step's f
            return derivative_(th, om, q1, q2, flow(u1, q1, par), flow(u2, q2, par), par, jnt, s)

        @inline
        def substep(th, om, p1, p2, u1, u2, par, jnt, h, karnopp):
            """One sub-step of antagonist.step: the Karnopp mode, then one RK4 step of h."""
            s = karnopp and below(om, net_torque(th, p1, p2, par, jnt), jnt.omega_thr, jnt.tau_thr)
            om = 0.0 if s else om
            k1 = derivative(th, om, p1, p2, u1, u2, par, jnt, s)
            k2 = derivative(th + 0.5 * h * k1[0], om + 0.5 * h * k1[1], p1 + 0.5 * h * k1[2],
                            p2 + 0.5 * h * k1[3], u1, u2, par, jnt, s)
            k3 = derivative(th + 0.5 * h * k2[0], om + 0.5 * h * k2[1], p1 + 0.5 * h * k2[2],
                            p2 + 0.5 * h * k2[3], u1, u2, par, jnt, s)
            k4 = derivative(th + h * k3[0], om + h * k3[1], p1 + h * k3[2], p2 + h * k3[3], u1, u2, par, jnt,
                            s)
            w = h / 6.0
            return (th + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                    om + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
                    p1 + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
                    p2 + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))

        @fast.jit_closure(tag, noalias=True)
        def step_batch(theta, omega, p1, p2, u, c, cj, dt, substeps, karnopp):
            """The sub-step loop outside the loop over plants (as ``fast.make_kernels``' batch step),
            so that the inner loop is one straight body over plants."""
            h = dt / substeps
            for _ in range(substeps):
                for i in range(theta.shape[0]):
                    theta[i], omega[i], p1[i], p2[i] = substep(
                        theta[i], omega[i], p1[i], p2[i], u[i, 0], u[i, 1], fast._par(c, i), _joint(cj, i), h,
                        karnopp)

        return types.SimpleNamespace(step_batch=step_batch)

else:  # pragma: no cover

    def make_kernels(valve: str) -> types.SimpleNamespace:
        raise ImportError("numba is not installed (a dependency of pma-gym): pip install numba")
