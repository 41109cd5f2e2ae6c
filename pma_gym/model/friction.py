"""Friction laws: viscous, and Karnopp stick-slip (thesis 3.1.1, 4.1.6, docs/model.md 1.4).

A law answers whether the load is stuck at a state (``FRICTIONS``: name -> stick test). In stick
the velocity is held at zero and the friction force equals the net force (eq. 4.16), so the
acceleration is zero; in slip the friction force is ``viscous_friction_force``, Ff = C*zdot.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from pma_gym.model import ops
from pma_gym.params import PMAParams


def viscous_friction_force(zdot: Any, params: PMAParams) -> Any:
    """Slipping friction Ff = C*zdot (thesis "proportional friction law", eq. 4.15), N."""
    return params.C * zdot


def never_stuck(zdot: Any, f_net: Any, params: PMAParams) -> Any:
    """The viscous law has no stick phase."""
    return ops.false_like(zdot)


def below_thresholds(rate: Any, load: Any, rate_thr: Any, load_thr: Any) -> Any:
    """The Karnopp stick condition |rate| < rate_thr and |load| < load_thr, for a length (m/s, N)
    or a joint angle (rad/s, N m): the one place the rule is written."""
    return (np.abs(rate) < rate_thr) & (np.abs(load) < load_thr)


def karnopp_stuck(zdot: Any, f_net: Any, params: PMAParams) -> Any:
    """Karnopp stick test |zdot| < zdot_thr and |F_net| < F_thr (thesis 3.1.1, docs/model.md 1.4)."""
    return below_thresholds(zdot, f_net, params.zdot_thr, params.F_thr)


FRICTIONS: dict[str, Callable[[Any, Any, PMAParams], Any]] = {
    "viscous": never_stuck,
    "karnopp": karnopp_stuck,
}
