"""PMA lifting a vertical mass (thesis 4.1, docs/model.md 1.2)."""

from __future__ import annotations

from pma_gym.envs.base import PMAEnv
from pma_gym.plants import PLANTS


class PMALengthEnv(PMAEnv):
    """
    ## Description

    A McKibben pneumatic muscle, inflated through a proportional 5/3 valve, lifts a mass hung
    below it (thesis section 4.1). The task is to make the muscle length ``z`` follow the
    scenario's reference ``z_d(t)``. States ``(p, z, zdot)`` follow docs/model.md 1.2 (valve 4.1-4.3,
    pressure 4.6, forces 4.12/4.14, motion 4.27) with Karnopp stick-slip (3.1.1) or viscous
    friction, integrated with fixed-step RK4 (``substeps`` per control period ``dt``). The open
    loop is unstable (docs/model.md 1.6).

    ## Action Space

    `Box(-u_max, u_max, (1,), float32)`; out-of-range actions are clipped to the box, non-finite
    ones raise ``ValueError``.

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | valve command voltage U (4.1) | -u_max | u_max | V |

    ## Observation Space

    `Box(-10, 10, (9,), float32)`, each entry scaled to about [-1, 1] and clipped to the box.

    | Num | Observation | Scaling | Unit |
    |-----|-------------|---------|------|
    | 0 | muscle pressure p | (p - 3e5) / 2e5 | Pa |
    | 1 | muscle length z | (z - 0.065) / 0.015 | m |
    | 2 | length rate zdot | zdot / 0.02 | m/s |
    | 3 | tracking error z - z_d | / 0.005 | m |
    | 4 | reference z_d | (z_d - 0.065) / 0.015 | m |
    | 5 | z_d' | / 0.02 | m/s |
    | 6 | z_d'' | / 0.1 | m/s^2 |
    | 7 | z_d''' | / 1.0 | m/s^3 |
    | 8 | last applied voltage | U / u_max | V |

    ## Rewards

    ``r = -(w_e*(e/0.005)^2 + w_u*(U/u_max)^2 + w_du*((U - U_prev)/u_max)^2 + w_a*|e|/0.005)``
    with ``e = z - z_d`` in m and weights ``error_weight``, ``effort_weight``, ``rate_weight``,
    ``abs_error_weight`` (default 0). On
    termination ``termination_penalty`` per control step left in the scenario is subtracted, so
    leaving the working range never pays.

    ## Starting State

    At rest at the scenario's ``z_init`` (0.065 m for the thesis scenarios) with the static
    equilibrium pressure (4.48). ``reset(options={"state": (p, z, zdot)})`` overrides it,
    ``options={"scenario": ...}`` changes the scenario.

    ## Episode End

    Terminated when z <= z_min or z >= min(z_max, h/sqrt(3)) (docs/model.md 1.2) or the state is not
    finite, with ``info["termination_reason"]``; truncated at the scenario's duration (9 s for
    the thesis scenarios).

    ## Info

    ``t, p, z, zdot, zddot`` (plant's own acceleration, zero in stick), ``y`` (output), ``error``,
    ``ref`` (z_d and three derivatives, m), ``ref_output`` (same, output units), ``params`` (dict
    of current parameter values), ``plant_params`` (the same as the env holds them: its frozen
    ``PMAParams``), ``stick``, ``u`` (applied voltage), ``friction``, ``scenario``.

    ## Arguments

    ```python
    import gymnasium as gym, pma_gym
    env = gym.make("pma_gym/PMALength-v0", scenario="thesis-2", friction="karnopp",
                   valve="thesis", dt=1e-3, substeps=1, u_max=5.0, render_mode="rgb_array")
    ```

    ``scenario``: a name from ``pma_gym.scenarios.SCENARIOS`` (default ``"thesis-2"``;
    ``"random"`` draws a domain-randomised episode at each reset), a ``Scenario`` or a
    ``ScenarioSampler``. ``friction``: ``"karnopp"`` or ``"viscous"`` (default: the scenario's,
    else Karnopp). ``valve``: ``"thesis"`` or ``"physical"``. ``params``: a ``PMAParams`` or a
    dict of overrides of Table 4.1, under the scenario's own values.

    ## Version History

    * v0: initial version.
    """

    kind = PLANTS["length"]
