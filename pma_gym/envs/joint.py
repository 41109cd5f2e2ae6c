"""PMA lifting the lower link of a joint (thesis 4.3, docs/model.md 1.3)."""

from __future__ import annotations

from pma_gym.envs.base import PMAEnv
from pma_gym.plants import PLANTS


class PMAJointEnv(PMAEnv):
    """
    ## Description

    One muscle joins the midpoints of two links of length L; the fixed link lies on the ground,
    the other is lifted by the muscle and lowered by its weight (thesis section 4.3). The task
    is to make the joint angle ``alpha = 2*acos(1 + (z - z0)/L)`` (4.42) follow the scenario's
    reference ``alpha_d(t)``. The muscle sees the external force Fext = ms*g*cos(alpha)/
    sin(alpha/2) (4.47) in place of the weight; everything else is as in ``PMALengthEnv``.

    ## Action Space

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | valve command voltage U (4.1) | -u_max | u_max | V |

    Out-of-range actions are clipped, non-finite ones raise ``ValueError``.

    ## Observation Space

    `Box(-10, 10, (9,), float32)`.

    | Num | Observation | Scaling | Unit |
    |-----|-------------|---------|------|
    | 0 | muscle pressure p | (p - 3e5) / 2e5 | Pa |
    | 1 | joint angle alpha | (alpha - 0.75) / 0.75 | rad |
    | 2 | angle rate alpha_dot (5.39) | / 1.0 | rad/s |
    | 3 | tracking error alpha - alpha_d | / 0.2 | rad |
    | 4 | reference alpha_d | (alpha_d - 0.75) / 0.75 | rad |
    | 5 | alpha_d' | / 1.0 | rad/s |
    | 6 | alpha_d'' | / 5.0 | rad/s^2 |
    | 7 | alpha_d''' | / 25.0 | rad/s^3 |
    | 8 | last applied voltage | U / u_max | V |

    ## Rewards

    ``r = -(w_e*(e/0.2)^2 + w_u*(U/u_max)^2 + w_du*((U - U_prev)/u_max)^2 + w_a*|e|/0.2)``,
    ``e = alpha - alpha_d`` in rad (``w_a``: ``abs_error_weight``, default 0), minus
    ``termination_penalty`` per remaining control step on termination.

    ## Starting State

    At rest at ``z_init`` (0.065 m, alpha = 1.066 rad, for the thesis scenarios) with the
    equilibrium pressure (4.48); overridable with ``options={"state": (p, z, zdot)}``.

    ## Episode End

    Terminated when z <= z_min (alpha >= 1.505 rad), z >= z0 (the joint straightens, alpha = 0,
    where Fext is undefined), z >= min(z_max, h/sqrt(3)), or a non-finite state, with
    ``info["termination_reason"]``; truncated at the scenario's end. Fext grows without bound as
    z -> z0: a step that straightens the joint may end with a Runge-Kutta stage beyond z0 and a
    non-finite state, and is reported as ``"joint_straight"`` too (the state from before the step
    would reach z0 within ``pma_gym.envs.rules.REACH`` at its velocity); the observation stays finite.

    ## Info

    As ``PMALengthEnv``, plus ``alpha``; ``ref`` is the reference mapped to length (docs/model.md 1.3
    chain rule), ``ref_output`` the angle reference.

    ## Arguments

    ```python
    env = gym.make("pma_gym/PMAJoint-v0", scenario="thesis-6", friction="karnopp")
    ```

    Default scenario ``"thesis-6"``; other arguments as ``PMALengthEnv``.

    ## Version History

    * v0: initial version.
    """

    kind = PLANTS["joint"]
