"""Muscle volume, forces and pressure dynamics (thesis 4.6-4.14, A.16)."""

from __future__ import annotations

from typing import Any

from pma_gym.params import PMAParams


def muscle_volume(z: Any, params: PMAParams) -> Any:
    """Muscle volume V(z) = a8*z - a9*z^3 (thesis eq. 4.8, A.16), m^3."""
    return params.a8 * z - params.a9 * (z * z * z)  # z*z*z: numpy's z**3 is a slow general power


def muscle_volume_slope(z: Any, params: PMAParams) -> Any:
    """dV/dz = a8 - a10*z^2 (thesis eq. 4.8 differentiated), m^2; positive below h/sqrt(3)."""
    return params.a8 - params.a10 * z**2


def pressure_rate(p: Any, z: Any, zdot: Any, mdot: Any, params: PMAParams) -> Any:
    """pdot = (a7*mdot - chi*p*dV/dz*zdot) / V (thesis eq. 4.6), Pa/s."""
    return (params.a7 * mdot - params.chi * p * muscle_volume_slope(z, params) * zdot) / muscle_volume(
        z, params
    )


def muscle_force(p: Any, z: Any, params: PMAParams) -> Any:
    """Longitudinal muscle force Fm = (p - p0) * dV/dz (thesis eq. 4.12), N; pulls against +z."""
    return (p - params.p0) * muscle_volume_slope(z, params)


def elastic_force(z: Any, params: PMAParams) -> Any:
    """Elastic force of the muscle Fe = K*z (thesis eq. 4.14), N; against +z."""
    return params.K * z
