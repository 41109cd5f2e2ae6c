"""Loads on the muscle: a vertical mass or the lower link of a joint (thesis 4.3, docs/model.md 1.3)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from pma_gym.model import ops
from pma_gym.params import PMAParams


def vertical_load_force(z: Any, params: PMAParams) -> Any:
    """Weight of the vertically hung mass F_load = ms*g (thesis eq. 4.9), N; along +z."""
    return params.ms * params.g * ops.ones_like(z)


def joint_angle(z: Any, params: PMAParams) -> Any:
    """Joint angle alpha = 2*acos(1 + (z - z0)/L) (thesis eq. 4.42), rad."""
    return 2.0 * ops.arccos(1.0 + (z - params.z0) / params.L)


def joint_length(alpha: Any, params: PMAParams) -> Any:
    """Muscle length z = L*(cos(alpha/2) - 1) + z0 (thesis eq. 4.43, parenthesis as docs/model.md 1.3), m."""
    return params.L * (np.cos(alpha / 2.0) - 1.0) + params.z0


def joint_external_force(z: Any, params: PMAParams) -> Any:
    """External force of the joint Fext = ms*g*cos(alpha)/sin(alpha/2) (thesis eq. 4.47), N.

    With w = cos(alpha/2) = 1 + (z - z0)/L (4.42): cos(alpha) = 2w^2 - 1 and sin(alpha/2) =
    sqrt(1 - w^2), so the force needs no trigonometric function of z (same value, faster).
    """
    w = 1.0 + (z - params.z0) / params.L
    return params.ms * params.g * (2.0 * w * w - 1.0) / ops.sqrt(1.0 - w * w)


def joint_angle_rate(z: Any, zdot: Any, params: PMAParams) -> Any:
    """alpha_dot = -2*zdot / (L*sqrt(1 - (1 + (z - z0)/L)^2)) (thesis eq. 5.39), rad/s."""
    w = 1.0 + (z - params.z0) / params.L
    return -2.0 * zdot / (params.L * ops.sqrt(1.0 - w**2))


def joint_external_force_rate(z: Any, zdot: Any, params: PMAParams) -> Any:
    """dFext/dt (thesis eq. 5.40, docs/model.md 1.3), N/s."""
    alpha = joint_angle(z, params)
    alpha_dot = joint_angle_rate(z, zdot, params)
    s2 = np.sin(alpha / 2.0)
    return (
        -params.ms
        * params.g
        * alpha_dot
        * (np.sin(alpha) * s2 + 0.5 * np.cos(alpha / 2.0) * np.cos(alpha))
        / s2**2
    )


def angle_to_length_derivatives(
    alpha: Any, d1: Any, d2: Any, d3: Any, params: PMAParams
) -> tuple[Any, Any, Any, Any]:
    """Map an angle trajectory and three derivatives to the length ones (chain rule, docs/model.md 1.3)."""
    s, c, L = np.sin(alpha / 2.0), np.cos(alpha / 2.0), params.L
    z = joint_length(alpha, params)
    z1 = -(L / 2) * s * d1
    z2 = -(L / 4) * c * d1**2 - (L / 2) * s * d2
    z3 = (L / 8) * s * d1**3 - (3 * L / 4) * c * d1 * d2 - (L / 2) * s * d3
    return z, z1, z2, z3


def length_output(z: Any, params: PMAParams) -> Any:
    """The vertical load's output is the length itself (and so is its inverse), m."""
    return z


def length_output_rate(z: Any, zdot: Any, params: PMAParams) -> Any:
    """The rate of the length output, zdot, m/s."""
    return zdot


def length_derivatives(y: Any, d1: Any, d2: Any, d3: Any, params: PMAParams) -> tuple[Any, Any, Any, Any]:
    """A length reference and its derivatives are already in length units."""
    return y, d1, d2, d3


LOADS: dict[str, Callable[[Any, PMAParams], Any]] = {
    "vertical": vertical_load_force,
    "joint": joint_external_force,
}
