"""Classical controllers on the shared policy protocol."""

from baselines.protocol import ConstantPolicy, Policy

__all__ = ["ConstantPolicy", "Policy"]
