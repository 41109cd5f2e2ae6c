"""The training callbacks of ``train.train.train_into`` (SB3 ``BaseCallback`` subclasses).

Imported only once training starts: it imports stable-baselines3.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

from train.norm import save_stats


def normalisation_of(venv: Any) -> Any:
    """The env whose statistics are saved: under a frame stack over the normalisation, the one inside."""
    return venv.venv if isinstance(venv, VecFrameStack) else venv


class SaveNorm(BaseCallback):
    """``EvalCallback``'s ``callback_on_new_best``: keep the best model's normalisation statistics."""

    def __init__(self, vnorm: Any, path: Path) -> None:
        super().__init__()
        self.vnorm, self.path = vnorm, path

    def _on_step(self) -> bool:
        if isinstance(self.vnorm, VecNormalize):
            save_stats(self.vnorm, self.path)
        return True


class WallClock(BaseCallback):
    """Stop the training once ``max_wall_s`` (None: no limit) have passed since ``t0``."""

    def __init__(self, max_wall_s: float | None, t0: float) -> None:
        super().__init__()
        self.max_wall_s, self.t0 = max_wall_s, t0

    def _on_step(self) -> bool:
        return self.max_wall_s is None or time.time() - self.t0 < self.max_wall_s


class Checkpoint(BaseCallback):
    """Every ``every`` calls: the model, its statistics (JSON) and a line ``steps,wall_s`` of
    ``progress.csv`` in ``folder`` (for time-to-target)."""

    def __init__(self, every: int, folder: Path, algo: str, vnorm: Any, t0: float) -> None:
        super().__init__()
        self.every, self.folder, self.algo, self.vnorm, self.t0 = every, folder, algo, vnorm, t0

    def _on_step(self) -> bool:
        if self.n_calls % self.every == 0:
            d, steps = self.folder, self.num_timesteps
            d.mkdir(exist_ok=True)
            self.model.save(str(d / f"{self.algo}_{steps}_steps.zip"))
            if isinstance(self.vnorm, VecNormalize):
                save_stats(self.vnorm, d / f"vecnormalize_{steps}_steps.json")
            with open(d / "progress.csv", "a") as fh:
                fh.write(f"{steps},{time.time() - self.t0:.1f}\n")
        return True
