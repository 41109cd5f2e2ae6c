"""Muscle volume, forces and pressure dynamics (thesis 4.6-4.14, A.16) and the force laws.

Two force laws, chosen by name from ``FORCE_LAWS`` or passed as a ``ForceLaw``:

* ``"thesis"`` (default): Fm = (p - p0) dV/dz (4.12), used on z in (z_min, min(z_max, h/sqrt(3)));
* ``"physical"``: Fm = -(p - p0) dV/dz, Chou and Hannaford's virtual-work force on the same
  volume (4.8), used on z in (h/sqrt(3), z_max], where it pulls and falls to zero at maximal
  contraction as measured on braided muscles (Chou & Hannaford 1996; Tondu & Lopez 2000).

Both are linear in p - p0, so the static equilibrium is p = p0 + (F_load - K z) / (dFm/dp).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pma_gym.model import ops
from pma_gym.params import PMAParams
from pma_gym.validation import resolve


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


# --- force laws: the thesis' (4.12) and the physically consistent one (virtual work) ---------
# Each is a plain numpy expression of (p, z, params) with no branching on values, so that the
# numba kernels can compile it like the other model functions.


def muscle_force_dp(p: Any, z: Any, params: PMAParams) -> Any:
    """dFm/dp of the thesis law (4.12): dV/dz, m^2."""
    return muscle_volume_slope(z, params) + 0.0 * p


def muscle_force_dz(p: Any, z: Any, params: PMAParams) -> Any:
    """dFm/dz of the thesis law (4.12): (p - p0) * d2V/dz2 = -2*a10*z*(p - p0), N/m."""
    return -2.0 * params.a10 * z * (p - params.p0)


def physical_muscle_force(p: Any, z: Any, params: PMAParams) -> Any:
    """Pulling force by virtual work Fm = -(p - p0) dV/dz = (p - p0)(a10 z^2 - a8), N.

    Chou and Hannaford's braided muscle with the thesis' volume (4.8): the gas does p dV while
    the load moves by dz. Positive (pulling against +z) only for z > h/sqrt(3), where the braid
    angle is below 54.7 deg; zero there (maximal contraction), growing as the muscle stretches.
    """
    return (p - params.p0) * (params.a10 * z * z - params.a8)


def physical_muscle_force_dp(p: Any, z: Any, params: PMAParams) -> Any:
    """dFm/dp of the physical law: -dV/dz = a10 z^2 - a8, m^2 (> 0 on the pulling branch)."""
    return params.a10 * z * z - params.a8 + 0.0 * p


def physical_muscle_force_dz(p: Any, z: Any, params: PMAParams) -> Any:
    """dFm/dz of the physical law: 2*a10*z*(p - p0), N/m (a stiffness: > 0 for p > p0)."""
    return 2.0 * params.a10 * z * (p - params.p0)


def physical_force_zero_length(params: PMAParams) -> Any:
    """Length where the physical force vanishes, h/sqrt(3), m: the lower end of its branch."""
    return params.h / ops.sqrt(3.0)


def thesis_law_lengths(params: PMAParams) -> tuple[Any, Any]:
    """Lengths the thesis law is used on: (z_min, min(z_max, h/sqrt(3))), m (docs/model.md 1.2)."""
    return params.z_min, params.z_upper


def physical_law_lengths(params: PMAParams) -> tuple[Any, Any]:
    """Lengths the physical law is used on: (max(z_min, h/sqrt(3)), z_max), m (its pulling branch)."""
    return np.maximum(params.z_min, physical_force_zero_length(params)), params.z_max


@dataclass(frozen=True)
class ForceLaw:
    """A muscle force law Fm(p, z) with the partials the flatness controller needs.

    ``force``, ``dforce_dp``, ``dforce_dz`` take ``(p, z, params)`` (any batch shape) and are
    plain numpy expressions, so the numba kernels can compile them. ``lengths(params)`` gives
    the open lower and closed upper end (m) of the lengths the law is meant for; Fm must be
    linear in p - p0 (both laws here are), which ``equilibrium_pressure`` relies on.
    """

    name: str
    force: Callable[[Any, Any, PMAParams], Any]
    dforce_dp: Callable[[Any, Any, PMAParams], Any]
    dforce_dz: Callable[[Any, Any, PMAParams], Any]
    lengths: Callable[[PMAParams], tuple[Any, Any]]
    description: str = ""

    def z_min(self, params: PMAParams) -> Any:
        """Lower (open) end of the law's length range, m."""
        return self.lengths(params)[0]

    def z_max(self, params: PMAParams) -> Any:
        """Upper end of the law's length range, m."""
        return self.lengths(params)[1]

    def equilibrium_pressure(self, z: Any, load_force: Any, params: PMAParams) -> Any:
        """Pressure holding length z at rest: p = p0 + (F_load - K z) / (dFm/dp) (thesis 4.48), Pa."""
        return (load_force - elastic_force(z, params)) / self.dforce_dp(params.p0, z, params) + params.p0

    def check_lengths(self, z: Any, params: PMAParams, what: str = "z") -> None:
        """ValueError unless every length lies in the law's range (z_min, z_max] (names both)."""
        lo, hi = self.lengths(params)
        zz = np.asarray(z, dtype=float)
        ok = np.isfinite(zz) & (zz > lo) & (zz <= hi)
        if not np.all(ok):
            bad = zz[~ok] if zz.ndim else zz
            raise ValueError(
                f"{what} = {np.round(bad, 6).tolist()} m is outside the working branch of the "
                f"{self.name!r} force law, ({np.min(lo):.6g}, {np.max(hi):.6g}] m"
            )


THESIS_LAW = ForceLaw(
    "thesis", muscle_force, muscle_force_dp, muscle_force_dz, thesis_law_lengths,
    "Fm = (p - p0) dV/dz (thesis 4.12); pulls for z < h/sqrt(3), largest at maximal contraction",
)
PHYSICAL_LAW = ForceLaw(
    "physical", physical_muscle_force, physical_muscle_force_dp, physical_muscle_force_dz,
    physical_law_lengths,
    "Fm = -(p - p0) dV/dz (virtual work, Chou & Hannaford 1996); pulls for z > h/sqrt(3)",
)

FORCE_LAWS: dict[str, ForceLaw] = {"thesis": THESIS_LAW, "physical": PHYSICAL_LAW}


def tondu_lopez_law(k: float) -> ForceLaw:
    """The physical law with Tondu and Lopez's end-effect factor k (2000): contraction k times as large.

    With the contraction eps = (l0 - z)/l0 from the rest length l0 = z_max, Tondu and Lopez
    write F = pi r0^2 (p - p0) [a (1 - k eps)^2 - b]; on the thesis geometry this is the
    physical law at the effective length z_e = l0 - k (l0 - z). k = 1 is the physical law;
    k > 1 (shorter end cones contract less) moves the zero-force length up to
    l0 - (l0 - h/sqrt(3))/k. k is fitted to a muscle (Tondu and Lopez fit it against pressure).
    The functions are closures over k: fine for numpy; the numba kernels compile the
    registered laws of ``FORCE_LAWS``.
    """
    if isinstance(k, bool) or not isinstance(k, (int, float, np.number)) or not (np.isfinite(k) and k >= 1):
        raise ValueError(f"tondu_lopez_law: k = {k!r} is not allowed; it must be a finite number >= 1")
    k = float(k)

    def z_eff(z: Any, params: PMAParams) -> Any:
        return params.z_max - k * (params.z_max - z)

    def force(p: Any, z: Any, params: PMAParams) -> Any:
        return physical_muscle_force(p, z_eff(z, params), params)

    def dforce_dp(p: Any, z: Any, params: PMAParams) -> Any:
        return physical_muscle_force_dp(p, z_eff(z, params), params)

    def dforce_dz(p: Any, z: Any, params: PMAParams) -> Any:
        return k * physical_muscle_force_dz(p, z_eff(z, params), params)

    def lengths(params: PMAParams) -> tuple[Any, Any]:
        zero = params.z_max - (params.z_max - physical_force_zero_length(params)) / k
        return np.maximum(params.z_min, zero), params.z_max

    return ForceLaw(f"tondu-lopez(k={k:g})", force, dforce_dp, dforce_dz, lengths,
                    "physical law with Tondu & Lopez's end-effect factor on the contraction")


def resolve_force_law(law: str | ForceLaw) -> ForceLaw:
    """A ``ForceLaw`` from a name of ``FORCE_LAWS`` or the object itself."""
    return resolve(law, FORCE_LAWS, ForceLaw,
                   "force_law = {value!r}; valid names are {names} (or a ForceLaw)")
