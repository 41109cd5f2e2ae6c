"""VecNormalize statistics as JSON: numbers only, so loading an agent folder runs no pickled code.

``pma-gym train`` writes ``vecnormalize.json`` / ``vecnormalize_best.json`` (observation and
return mean, variance and count, clip limits, epsilon, gamma). SB3's own ``VecNormalize.save``
is a pickle, which runs whatever code it holds when loaded; folders from before hold only that.
``python -m train.norm DIR ...`` converts such a folder once (it unpickles: only for folders you
made or trust).
"""

from __future__ import annotations

import argparse
import json
import math
import pickle
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = "pma_gym vecnormalize 1"


@dataclass(frozen=True)
class NormStats:
    """The saved numbers of a VecNormalize (``vec_normalize`` puts them back into one)."""

    norm_obs: bool
    obs_mean: np.ndarray
    obs_var: np.ndarray
    obs_count: float
    clip_obs: float
    epsilon: float
    norm_reward: bool = False
    ret_mean: float = 0.0
    ret_var: float = 1.0
    ret_count: float = 0.0
    clip_reward: float = 10.0
    gamma: float = 0.99

    def vec_normalize(self, venv: Any) -> Any:
        """SB3's ``VecNormalize`` over ``venv`` holding these statistics, not training (its
        ``normalize_obs`` is what the agent saw in training); built without unpickling."""
        from stable_baselines3.common.running_mean_std import RunningMeanStd
        from stable_baselines3.common.vec_env import VecNormalize

        vn = VecNormalize(venv, training=False, norm_obs=self.norm_obs, norm_reward=self.norm_reward,
                          clip_obs=self.clip_obs, clip_reward=self.clip_reward, gamma=self.gamma,
                          epsilon=self.epsilon)
        vn.obs_rms = RunningMeanStd(shape=self.obs_mean.shape)
        vn.obs_rms.mean, vn.obs_rms.var, vn.obs_rms.count = self.obs_mean, self.obs_var, self.obs_count
        vn.ret_rms = RunningMeanStd(shape=())
        vn.ret_rms.mean, vn.ret_rms.var, vn.ret_rms.count = self.ret_mean, self.ret_var, self.ret_count
        return vn


def stats_dict(vn: Any) -> dict:
    """The JSON-able statistics of a ``VecNormalize`` (or an unpickled one)."""
    obs, ret = vn.obs_rms, vn.ret_rms
    return {
        "format": FORMAT, "norm_obs": bool(vn.norm_obs), "norm_reward": bool(vn.norm_reward),
        "clip_obs": float(vn.clip_obs), "clip_reward": float(vn.clip_reward), "epsilon": float(vn.epsilon),
        "gamma": float(vn.gamma),
        "obs_rms": {"mean": np.asarray(obs.mean, float).tolist(), "var": np.asarray(obs.var, float).tolist(),
                    "count": float(obs.count)},
        "ret_rms": {"mean": float(np.asarray(ret.mean).reshape(-1)[0]),
                    "var": float(np.asarray(ret.var).reshape(-1)[0]), "count": float(ret.count)},
    }


def save_stats(vn: Any, path: str | Path) -> None:
    """Write ``vn``'s statistics to ``path`` (JSON; floats round-trip exactly)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(stats_dict(vn), indent=1))
    tmp.replace(path)  # a reader never sees half a file


def from_dict(d: dict, where: str) -> NormStats:
    """``NormStats`` from the JSON dict, a ``ValueError`` naming ``where`` if anything is off."""
    try:
        if d.get("format") != FORMAT:
            raise ValueError(f"format {d.get('format')!r}, expected {FORMAT!r}")
        mean = np.asarray(d["obs_rms"]["mean"], dtype=float)
        var = np.asarray(d["obs_rms"]["var"], dtype=float)
        st = NormStats(
            norm_obs=bool(d["norm_obs"]), obs_mean=mean, obs_var=var, obs_count=float(d["obs_rms"]["count"]),
            clip_obs=float(d["clip_obs"]), epsilon=float(d["epsilon"]), norm_reward=bool(d["norm_reward"]),
            ret_mean=float(d["ret_rms"]["mean"]), ret_var=float(d["ret_rms"]["var"]),
            ret_count=float(d["ret_rms"]["count"]), clip_reward=float(d["clip_reward"]),
            gamma=float(d["gamma"]))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"{where} is not a VecNormalize statistics file "
                         f"({type(exc).__name__}: {exc})") from None
    if mean.ndim != 1 or mean.shape != var.shape or not (np.all(np.isfinite(mean)) and np.all(var >= 0)) \
            or not (math.isfinite(st.clip_obs) and st.clip_obs > 0 and st.epsilon > 0):
        raise ValueError(f"{where}: observation mean/var shapes {mean.shape}/{var.shape}, "
                         f"clip_obs {st.clip_obs} or epsilon {st.epsilon} are not valid statistics")
    return st


def load_stats(path: str | Path) -> NormStats:
    """Read a ``vecnormalize*.json`` (no code runs); one-line ``ValueError`` naming the file."""
    path = Path(path)
    try:
        d = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not valid JSON (truncated or damaged?): {exc}") from None
    if not isinstance(d, dict):
        raise ValueError(f"{path} is not a VecNormalize statistics file (not a JSON object)")
    return from_dict(d, str(path))


def load_pickle_stats(path: str | Path) -> NormStats:
    """Read a legacy ``vecnormalize*.pkl``. It UNPICKLES: any code in the file runs. Trusted files only."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            vn = pickle.load(fh)  # noqa: S301 - the caller opted in (--trust-pickle / conversion)
        d = stats_dict(vn)
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError, ValueError,
            IndexError) as exc:
        raise ValueError(f"{path} is not a readable VecNormalize pickle (truncated or damaged?): "
                         f"{type(exc).__name__}: {exc}") from None
    return from_dict(d, str(path))


def convert_folder(folder: str | Path, remove: bool = False) -> list[Path]:
    """Write ``X.json`` beside each ``vecnormalize*.pkl`` of ``folder`` (unpickling it); returns the
    JSON files. ``remove`` deletes each pickle once its JSON is written."""
    written = []
    for pkl in sorted(Path(folder).glob("vecnormalize*.pkl")):
        st = load_pickle_stats(pkl)
        out = pkl.with_suffix(".json")
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(json.dumps(_dict_of(st), indent=1))
        tmp.replace(out)
        if remove:
            pkl.unlink()
        written.append(out)
    return written


def _dict_of(st: NormStats) -> dict:
    return {"format": FORMAT, "norm_obs": st.norm_obs, "norm_reward": st.norm_reward, "clip_obs": st.clip_obs,
            "clip_reward": st.clip_reward, "epsilon": st.epsilon, "gamma": st.gamma,
            "obs_rms": {"mean": st.obs_mean.tolist(), "var": st.obs_var.tolist(), "count": st.obs_count},
            "ret_rms": {"mean": st.ret_mean, "var": st.ret_var, "count": st.ret_count}}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m train.norm",
        description="Convert an agent folder's vecnormalize*.pkl to vecnormalize*.json. This unpickles "
                    "the files, which runs any code they hold: only for folders you made or trust.")
    p.add_argument("folders", nargs="+", metavar="DIR")
    p.add_argument("--remove", action="store_true", help="delete each pickle once converted")
    args = p.parse_args(argv)
    try:
        for folder in args.folders:
            if not Path(folder).is_dir():
                raise ValueError(f"{folder!r} is not a folder")
            files = convert_folder(folder, args.remove)
            print(f"{folder}: " + (", ".join(f.name for f in files) if files else "no vecnormalize*.pkl"))
    except (ValueError, OSError) as exc:
        print(f"python -m train.norm: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
