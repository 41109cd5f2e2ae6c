"""The benchmark's baseline policies by name, also at a coarser control period or with tuned settings.

Names:

* ``flatness-oracle``, ``flatness-nominal``, ``pid``: the controllers at every env step (1 ms);
* ``rig-flatness-oracle``, ``rig-flatness-nominal``: the flatness controller made ready for a rig
  (``baselines.rig``: valve lag, dead time and sensing delay compensated, an EKF on the readings);
* ``rig-pid``: the PID's cascade on that controller's state estimate and valve inversion
  (``baselines.rig_pid``, the model ``nominal_params(scenario)``);
* ``NAME@10ms`` (any period that is a whole number of env steps): the same controller asked for a
  voltage every 10 ms and held in between (zero-order hold), as the agents act;
* a baseline sweep folder (``pma-gym sweep --kind baseline``; its ``best.yml`` names the
  controller, the period and the tuned poles or gains): the tuned controller.

``build(name, scenario)`` gives a fresh policy for one run. The nominal flatness controller
believes ``nominal_params(scenario)``; the PID's feed-forward keeps its tuning point.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pma_gym.scenarios import nominal_params
from pma_gym.validation import hold_count

BASES = ("flatness-oracle", "flatness-nominal", "pid", "rig-flatness-oracle", "rig-flatness-nominal",
         "rig-pid")
#: the bases whose tuned setting is the PID's four gains (the others: the flatness law's poles)
PID_BASES = ("pid", "rig-pid")
SIM_DT = 1e-3
_PERIOD = re.compile(r"^(?P<base>[a-z-]+)@(?P<ms>\d+(\.\d+)?)ms$")


@dataclass(frozen=True)
class BaselineConfig:
    """One baseline: controller ``base``, period [s] (``None``: every env step), tuned settings."""

    base: str
    control_period: float | None = None
    poles: tuple[float, ...] | None = None  # flatness: the three error poles
    gains: tuple[float, ...] | None = None  # PID: (Kp, Ki, Kd, Kp_p)
    label: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.base not in BASES:
            raise ValueError(f"baseline {self.base!r} is not allowed; valid are {list(BASES)}")
        if self.control_period is not None:
            if hold_count(self.control_period, SIM_DT) is None:
                raise ValueError(f"control period {self.control_period!r} s of {self.base!r} must be a "
                                 f"positive multiple of the {SIM_DT * 1e3:g} ms env step")
        if self.control_period is not None and self.base.startswith("rig-"):
            raise ValueError(f"{self.base!r} acts at every env step (its predictor buffers each command)")
        if self.poles is not None and self.base in PID_BASES:
            raise ValueError("poles are a flatness controller's setting, not the PID's")
        if self.gains is not None and self.base not in PID_BASES:
            raise ValueError(f"gains are the PID's setting, not {self.base!r}'s")


def parse(spec: str) -> BaselineConfig:
    """A baseline name (see the module docstring) -> its config; an unknown name raises, listing
    the valid forms."""
    if spec in BASES:
        return BaselineConfig(spec, label=spec)
    m = _PERIOD.match(spec)
    if m and m["base"] in BASES:
        return BaselineConfig(m["base"], float(m["ms"]) * 1e-3, label=spec)
    best = Path(spec) / "best.yml"
    if best.is_file():
        cfg = yaml.safe_load(best.read_text()) or {}
        if cfg.get("kind") == "baseline":
            b = cfg["baseline"]
            return BaselineConfig(
                b["base"], b.get("control_period"),
                tuple(b["poles"]) if b.get("poles") is not None else None,
                tuple(b["gains"]) if b.get("gains") is not None else None,
                label=Path(spec).name)
    raise ValueError(f"baseline {spec!r} is not allowed; valid are {list(BASES)}, NAME@<period>ms "
                     "(e.g. flatness-nominal@10ms) or a `pma-gym sweep --kind baseline` folder")


def is_baseline(spec: str) -> bool:
    """Whether ``spec`` names a baseline (an agent folder otherwise); ``NAME@...`` always does, so
    that a bad period gets the baseline's error rather than a missing folder's."""
    if "@" in spec and not Path(spec).exists():
        return True
    try:
        parse(spec)
    except (ValueError, KeyError, TypeError):
        return False
    return True


class HeldPolicy:
    """Zero-order hold: ``policy`` is asked every ``control_period`` seconds, its action held between."""

    def __init__(self, policy: Any, control_period: float) -> None:
        self.policy, self.control_period = policy, float(control_period)
        self._hold, self._k, self._a = 1, 0, None

    def reset(self, env: Any = None) -> None:
        self.policy.reset(env)
        dt = float(getattr(getattr(env, "unwrapped", env), "dt", SIM_DT))
        hold = hold_count(self.control_period, dt)
        if hold is None:
            raise ValueError(f"control period {self.control_period:g} s is not a multiple of the env "
                             f"step dt = {dt:g} s")
        self._hold, self._k, self._a = hold, 0, None

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if self._k % self._hold == 0:
            self._a = self.policy.act(obs, info)
        self._k += 1
        return self._a


def build(config: BaselineConfig | str, scenario: Any, base: Any = None) -> Any:
    """A fresh policy of ``config`` for one run of ``scenario``; ``base`` (a ``PMAParams``, default
    Table 4.1) is the plant's parameters outside the scenario's, which the nominal flatness
    controller knows too."""
    from baselines import PID, FlatnessController

    c = parse(config) if isinstance(config, str) else config
    if c.base == "pid":  # with a period its integrator steps by the period (PID.reset)
        kw = {"gains": c.gains} if c.gains is not None else {}
        policy = PID(plant=scenario.plant, control_period=c.control_period, **kw)
    elif c.base == "rig-pid":
        from baselines.rig_pid import RigPID

        policy = RigPID(plant=scenario.plant, gains=c.gains, params=nominal_params(scenario, base))
    elif c.base.startswith("rig-"):  # baselines.rig: through the rig's delays and valve
        from baselines.rig import RigFlatnessController

        knowledge = c.base.rsplit("-", 1)[1]
        kw = {"poles": c.poles} if c.poles is not None else {}
        if knowledge == "nominal":
            kw["params"] = nominal_params(scenario, base)
        policy = RigFlatnessController(plant=scenario.plant, knowledge=knowledge, **kw)
    else:
        knowledge = c.base.split("-", 1)[1]
        kw = {"poles": c.poles} if c.poles is not None else {}
        if knowledge == "nominal":
            kw["params"] = nominal_params(scenario, base)
        policy = FlatnessController(plant=scenario.plant, knowledge=knowledge,
                                    control_period=c.control_period, **kw)
    return policy if c.control_period is None else HeldPolicy(policy, c.control_period)
