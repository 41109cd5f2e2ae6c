"""Plant parameters (thesis Table 4.1) and the derived constants a1..a10 (thesis A.20-A.37).

One frozen dataclass holds every physical constant. Fields may be floats or numpy arrays of a
common batch shape (the vector env keeps one value per plant); every physics function broadcasts
over them. Derived constants are properties, so a changed ``ps`` or ``T`` (``with_changes``) can
never leave a stale ``a2`` behind.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

ATM = 101325.0  # Pa, one standard atmosphere

# field name -> (lower bound, lower inclusive?, upper bound, upper inclusive?, unit)
_RANGES: dict[str, tuple[float, bool, float, bool, str]] = {
    "R": (0.0, False, math.inf, False, "J/(kg K)"),
    "eta": (1.0, False, math.inf, False, "-"),
    "T": (0.0, False, math.inf, False, "K"),
    "p0": (0.0, False, math.inf, False, "Pa"),
    "ps": (0.0, False, math.inf, False, "Pa"),
    "c": (0.0, False, math.inf, False, "m^2/V"),
    "chi": (0.0, False, math.inf, False, "-"),
    "h": (0.0, False, math.inf, False, "m"),
    "f": (0.0, False, math.inf, False, "m"),
    "ms": (0.0, False, math.inf, False, "kg"),
    "g": (0.0, True, math.inf, False, "m/s^2"),
    "C": (0.0, True, math.inf, False, "kg/s"),
    "K": (0.0, True, math.inf, False, "N/m"),
    "zdot_thr": (0.0, True, math.inf, False, "m/s"),
    "F_thr": (0.0, True, math.inf, False, "N"),
    "L": (0.0, False, math.inf, False, "m"),
    "z0": (0.0, False, math.inf, False, "m"),
    "z_min": (0.0, False, math.inf, False, "m"),
    "z_max": (0.0, False, math.inf, False, "m"),
}


#: joint geometry for the physical force law (``PMAParams.physical_defaults``): the straight
#: joint at the muscle's maximal elongation, z0 = z_max, and a link L = 0.15 m. Through
#: z = z0 + L (cos(alpha/2) - 1) (4.43) the thesis' joint angles 0.7 ... 1.3 rad land at
#: z = 0.134 ... 0.112 m, inside the pulling branch (h/sqrt(3), z_max] = (0.0878, 0.143] m, which
#: the joint leaves only above alpha = 1.77 rad. L > z0 as the thesis geometry needs (4.34-4.39:
#: the attachments are L/2 from the joint and L - z0 = 7 mm of tendon is left).
PHYSICAL_JOINT: dict[str, float] = {"z0": 0.143, "L": 0.15}


def _show(v: Any) -> str:
    """A value as a message prints it: a scalar as the plain float (``0.044``, not
    ``np.float64(0.044)``), a batch as its array."""
    return repr(float(v)) if np.ndim(v) == 0 else repr(v)


def _describe(lo: float, lo_inc: bool, hi: float, hi_inc: bool) -> str:
    left = "[" if lo_inc else "("
    right = "]" if hi_inc else ")"
    return f"{left}{lo:g}, {hi:g}{right}"


def derived_constants(par: Any) -> dict[str, Any]:
    """The derived constants a1..a10 (A.20-A.37) of ``par`` (a ``PMAParams`` or anything with its
    field names; fields may be arrays): the one definition, for ``PMAParams`` and packed tables."""
    eta, R, T, ps, f, h = par.eta, par.R, par.T, par.ps, par.f, par.h
    k = 2 * eta / (R * T * (eta - 1))
    return dict(
        a1=par.c * ps,
        a2=k * ps ** (-2 / eta),
        a3=k * ps ** (-(eta + 2) / eta),
        a4=2 / eta,
        a5=(eta + 2) / eta,
        a7=par.chi * R * T,
        a8=math.pi / 4 * f**2,
        a9=math.pi / 4 * f**2 / h**2,
        a10=3 / 4 * math.pi * f**2 / h**2,
    )


@dataclass(frozen=True)
class PMAParams:
    """Physical parameters of the muscle, valve, load and joint (thesis Table 4.1, docs/model.md 1.1).

    Defaults are Table 4.1 with eta = 1.4 and ps = 3 atm (not the 1.41 / 5 atm of the init
    script in Appendix B.1, see docs/model.md 1.1). ``K`` is in N/m (the table prints m/s^2).
    Construction validates every field and raises ``ValueError`` naming the field, the value
    and the allowed range.
    """

    R: Any = 287.0  # gas constant of air, J/(kg K)
    eta: Any = 1.4  # specific heat ratio
    T: Any = 298.0  # gas = supply = ambient temperature, K
    p0: Any = ATM  # ambient pressure, Pa
    ps: Any = 3 * ATM  # supply pressure, Pa
    c: Any = 1e-7  # valve orifice area per volt, m^2/V
    chi: Any = 1.26  # polytropic exponent
    h: Any = 0.152  # helical fibre length, m
    f: Any = 0.0145  # diametric distance parameter, m
    ms: Any = 1.0  # driven mass, kg
    g: Any = 9.81  # gravity, m/s^2
    C: Any = 20.0  # viscous (slipping) friction constant, kg/s
    K: Any = 40.0  # elastic constant, N/m
    zdot_thr: Any = 1e-4  # Karnopp velocity threshold, m/s
    F_thr: Any = 0.5  # Karnopp force threshold, N
    L: Any = 0.1  # link length (joint), m
    z0: Any = 0.079  # muscle relaxation length (joint), m
    z_min: Any = 0.052  # length at maximum contraction, m
    z_max: Any = 0.143  # length at maximum elongation, m
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, (lo, lo_inc, hi, hi_inc, unit) in _RANGES.items():
            given = getattr(self, name)
            try:
                if np.asarray(given).dtype.kind not in "iuf":  # no bools, strings, None or objects
                    raise TypeError
                value = np.asarray(given, dtype=float)
                if value.size == 0:
                    raise TypeError
            except (TypeError, ValueError):
                raise ValueError(
                    f"PMAParams.{name} = {given!r} is not a number (or a non-empty array of numbers); "
                    f"allowed range {_describe(lo, lo_inc, hi, hi_inc)} {unit}"
                ) from None
            if isinstance(given, (list, tuple)):  # a batch given as a sequence: store it as an array
                object.__setattr__(self, name, value)
            ok = np.isfinite(value)
            ok &= (value >= lo) if lo_inc else (value > lo)
            ok &= (value <= hi) if hi_inc else (value < hi)
            if not np.all(ok):
                raise ValueError(
                    f"PMAParams.{name} = {_show(given)} is outside the allowed range "
                    f"{_describe(lo, lo_inc, hi, hi_inc)} {unit}"
                )
        if np.any(np.asarray(self.ps) <= np.asarray(self.p0)):
            raise ValueError(
                f"PMAParams.ps = {_show(self.ps)} Pa must be above the ambient pressure "
                f"p0 = {_show(self.p0)} Pa"
            )
        if np.any(np.asarray(self.z_min) >= np.asarray(self.z_max)):
            raise ValueError(
                f"PMAParams.z_min = {_show(self.z_min)} m must be below z_max = {_show(self.z_max)} m"
            )
        if np.any(np.asarray(self.z_min) >= self.z_upper):
            raise ValueError(
                f"PMAParams.z_min = {_show(self.z_min)} m must be below the working range's upper end "
                f"min(z_max, h/sqrt(3)) = {_show(self.z_upper)} m (h = {_show(self.h)} m)"
            )
        if np.any(np.asarray(self.L) <= np.asarray(self.z0)):
            raise ValueError(
                f"PMAParams.L = {_show(self.L)} m must be above the relaxation length "
                f"z0 = {_show(self.z0)} m (thesis 4.3: the muscle must be shorter than the link)"
            )

    # --- derived constants (A.20-A.37), cached per instance: instances are immutable ---
    def _derived(self) -> dict:
        if not self._cache:
            self._cache.update(derived_constants(self))
        return self._cache

    a1 = property(lambda self: self._derived()["a1"], doc="c*ps (A.20)")
    a2 = property(lambda self: self._derived()["a2"], doc="valve constant (A.21)")
    a3 = property(lambda self: self._derived()["a3"], doc="valve constant (A.22)")
    a4 = property(lambda self: self._derived()["a4"], doc="2/eta (A.23)")
    a5 = property(lambda self: self._derived()["a5"], doc="(eta+2)/eta (A.24)")
    a7 = property(lambda self: self._derived()["a7"], doc="chi*R*T (A.26)")
    a8 = property(lambda self: self._derived()["a8"], doc="pi/4*f^2 (A.35)")
    a9 = property(lambda self: self._derived()["a9"], doc="pi/4*f^2/h^2 (A.36)")
    a10 = property(lambda self: self._derived()["a10"], doc="3/4*pi*f^2/h^2 (A.37)")

    @property
    def z_upper(self) -> Any:
        """Upper end of the working range, min(z_max, h/sqrt(3)): dV/dz > 0 below it (docs/model.md 1.2)."""
        return np.minimum(self.z_max, self.h / math.sqrt(3.0))

    @classmethod
    def physical_defaults(cls, **changes: Any) -> PMAParams:
        """Table 4.1 with the joint geometry ``PHYSICAL_JOINT`` for the physical force law.

        The length plant needs no change: its pulling branch (h/sqrt(3), z_max] is inside the
        table's (z_min, z_max]. ``changes`` override any field (validated as usual).
        """
        return cls(**{**PHYSICAL_JOINT, **changes})

    def with_changes(self, **changes: Any) -> PMAParams:
        """A new, validated parameter set with some fields replaced (derived constants follow)."""
        unknown = sorted(set(changes) - set(_RANGES))
        if unknown:
            raise ValueError(
                f"unknown parameter(s) {unknown}; valid names are {sorted(_RANGES)}"
            )
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """The field values, for ``info["params"]`` and for saving configs."""
        return {name: getattr(self, name) for name in _RANGES}


PARAM_NAMES: tuple[str, ...] = tuple(_RANGES)
