"""Whether the ``train`` extra is installed: asked by the training, sweep and benchmark commands
before they start, so that a missing SB3 or torch is one readable line."""

from __future__ import annotations


def require_train_extra(what: str = "training") -> None:
    """A readable error where the ``train`` extra (SB3, torch) is not installed; ``what`` names
    the task that needs it ("training", "a trained agent")."""
    import importlib.util

    missing = [m for m in ("stable_baselines3", "torch") if importlib.util.find_spec(m) is None]
    if missing:
        raise ModuleNotFoundError(
            f"{missing} not installed; {what} needs torch and the train extra: on a CPU-only machine "
            "pip install torch --index-url https://download.pytorch.org/whl/cpu (with a GPU: pip install "
            "torch), then pip install 'pma-gym[train]'"
        )
