"""Classical controllers on the shared policy protocol."""

from baselines.flatness import FlatnessController, flatness_voltage, gains_from_poles
from baselines.pid import PID
from baselines.protocol import ConstantPolicy, Policy

__all__ = ["PID", "ConstantPolicy", "FlatnessController", "Policy", "flatness_voltage", "gains_from_poles"]
