"""A trained agent folder (``pma-gym train --out DIR``) as a policy on the shared protocol.

``AgentPolicy(DIR)`` runs in any PMA env whose step divides the agent's control period (the
benchmark uses 1 ms): it asks the network for an action every ``control_period`` seconds and
holds it in between. Residual agents recompute the nominal flatness voltage at every env step and
add the held correction through the ``train.residual.ResidualStep`` that training stepped with.

Trust: an agent folder is loaded without unpickling anything. The SB3 zip's entries that SB3
would cloudpickle (spaces, policy class, schedules, buffers) are rebuilt from its readable JSON
and from ``config.yml`` instead (``custom_objects``), the network weights are read by
``torch.load(weights_only=True)``, and the normalisation statistics come from
``vecnormalize*.json`` (``train.norm``). A folder that holds only the older
``vecnormalize*.pkl`` is refused unless ``trust_pickle=True``. What is still trusted: torch's
restricted weights loader, and the numbers themselves (a crafted folder can still make a bad
controller). Load only folders you made or trust.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from pma_gym.paramfile import read_yaml
from pma_gym.validation import steps_per_period
from train.algos import RECURRENT, algo_class, stacks_before_normalising
from train.norm import NormStats, load_pickle_stats, load_stats
from train.residual import NominalVoltages, ResidualRule, ResidualStep, nominal_controller

WHICH = ("best", "final")
#: module of the policy class each algorithm saves (``policy_class`` in the zip's JSON)
POLICY_MODULE = {"ppo": "stable_baselines3.common.policies", "sac": "stable_baselines3.sac.policies",
                 "td3": "stable_baselines3.td3.policies",
                 "recurrentppo": "sb3_contrib.common.recurrent.policies", "tqc": "sb3_contrib.tqc.policies",
                 "crossq": "sb3_contrib.crossq.policies"}


def load_config(folder: str | Path) -> dict:
    path = Path(folder) / "config.yml"
    cfg = read_yaml(path, str(path), f"{path} not found: {folder!r} is not a `pma-gym train` output folder")
    missing = [k for k in ("algo", "env_id", "hyperparams") if not isinstance(cfg, dict) or k not in cfg]
    if missing:
        raise ValueError(f"{path} lacks {missing}: {str(folder)!r} is not a `pma-gym train` output folder")
    if not any((Path(folder) / name).is_file() for name in ("best_model.zip", "model.zip")):
        raise FileNotFoundError(f"{folder!r} holds no best_model.zip or model.zip (the trained agent)")
    return cfg


def expects_normalized_obs(config: dict) -> bool:
    """Whether training normalised the observations (``normalize`` true, or a dict without
    ``norm_obs: false``: VecNormalize's default is to normalise them)."""
    norm = config.get("hyperparams", {}).get("normalize")
    if isinstance(norm, dict):
        return bool(norm.get("norm_obs", True))
    return bool(norm)


def agent_files(folder: str | Path, which: str = "best", trust_pickle: bool = False
                ) -> tuple[Path, NormStats | None]:
    """(model zip, normalisation statistics or None) of an agent folder, checked without torch.

    One-line errors: no such checkpoint; a damaged zip or one of another algorithm; a damaged
    statistics file (named); statistics missing
    while ``config.yml`` says the observations were normalised; only a pickle of them without
    ``trust_pickle``.
    """
    if which not in WHICH:
        raise ValueError(f"which = {which!r} is not allowed; valid values are {list(WHICH)}")
    folder = Path(folder)
    config = load_config(folder)
    stem = "best_model" if which == "best" and (folder / "best_model.zip").is_file() else "model"
    model = folder / f"{stem}.zip"
    if not model.is_file():
        raise FileNotFoundError(f"{model} not found (committed results keep only best_model.zip; "
                                "use --which best)")
    zip_data(model, config["algo"])  # readable, and config.yml's algorithm
    names = ["vecnormalize_best", "vecnormalize"] if stem == "best_model" else ["vecnormalize"]
    for name in names:
        if (folder / f"{name}.json").is_file():
            return model, load_stats(folder / f"{name}.json")
        pkl = folder / f"{name}.pkl"
        if pkl.is_file():
            if not trust_pickle:
                raise ValueError(
                    f"{pkl} is a pickle (loading it runs any code it holds) and {folder} has no {name}.json; "
                    f"if you made or trust this folder, convert it once with `python -m train.norm {folder}` "
                    "or pass --trust-pickle")
            return model, load_pickle_stats(pkl)
    if expects_normalized_obs(config):
        raise FileNotFoundError(
            f"{folder} has no {names[0]}.json although config.yml says the agent was trained on normalised "
            "observations (normalize: norm_obs); without it the agent would act on raw observations")
    return model, None


def _box(entry: dict, where: str) -> Any:
    """A gymnasium ``Box`` from the readable fields SB3 writes beside a pickled space."""
    from gymnasium.spaces import Box

    try:
        if "Box" not in entry.get(":type:", ""):
            raise ValueError(f"type {entry.get(':type:')}")
        shape = tuple(entry["_shape"])
        low, high = (np.array(str(entry[k]).strip("[]").split(), dtype=float) for k in ("low", "high"))
        dtype = np.dtype(entry["dtype"])
        return Box(low.reshape(shape).astype(dtype), high.reshape(shape).astype(dtype), shape, dtype=dtype)
    except (KeyError, ValueError, TypeError) as exc:
        raise ValueError(f"{where}: cannot read a 1-D Box space from its JSON ({exc})") from None


def zip_data(path: Path, algo: str) -> dict:
    """The JSON part of an SB3 zip (no pickle read), checked to hold a policy of ``algo``."""
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError, EOFError) as exc:
        raise ValueError(f"{path} is not a readable SB3 model zip (truncated or damaged?): {exc}") from None
    entry = data.get("policy_class") if isinstance(data, dict) else None
    module = entry.get("__module__") if isinstance(entry, dict) else None
    if algo not in POLICY_MODULE:
        raise ValueError(f"config.yml beside {path.name}: algo {algo!r}; valid are {list(POLICY_MODULE)}")
    if module != POLICY_MODULE[algo]:
        found = [a for a, m in POLICY_MODULE.items() if m == module]
        raise ValueError(f"{path} holds a {found[0] if found else module} policy, but config.yml says "
                         f"algo: {algo}")
    return data


def load_model(path: str | Path, algo: str, config: dict) -> Any:
    """The SB3 model in ``path``, loaded with nothing unpickled (see the module docstring)."""
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit

    from train.config import build_algo_kwargs

    path = Path(path)
    data = zip_data(path, algo)
    cls = algo_class(algo)
    hp = config.get("hyperparams", {})
    custom: dict[str, Any] = {}
    for key, entry in data.items():
        if not (isinstance(entry, dict) and ":serialized:" in entry):
            continue
        if key in ("observation_space", "action_space"):
            custom[key] = _box(entry, str(path))
        elif key == "policy_class":
            custom[key] = cls.policy_aliases[hp.get("policy", "MlpPolicy")]
        elif key == "policy_kwargs":  # a pickled class inside: rebuild it from config.yml
            custom[key] = build_algo_kwargs({"policy_kwargs": hp.get("policy_kwargs", {})})["policy_kwargs"]
        elif key in ("lr_schedule", "clip_range", "learning_rate"):  # training only (a lin_X schedule
            # is a lambda, not stored): any value serves for prediction
            custom[key] = 0.0 if key != "lr_schedule" else (lambda _: 0.0)
        elif key == "train_freq":
            custom[key] = TrainFreq(1, TrainFrequencyUnit.STEP)
        elif key == "target_entropy":  # the entropy-tuning target of SAC-like agents: training only
            custom[key] = -1.0
        else:  # training state (last obs, episode buffers, buffer classes): SB3's defaults
            custom[key] = None
    try:
        return cls.load(str(path), device="cpu", custom_objects=custom)
    except (RuntimeError, ValueError, KeyError, AttributeError, TypeError, zipfile.BadZipFile,
            EOFError) as exc:
        raise ValueError(f"{path}: cannot load it as the {algo} agent of config.yml: "
                         f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}") from None


def _feed_class() -> type:
    """``Feed``: a ``VecEnv`` of one env that shows the agent the observation it is given, so that
    SB3's own ``VecFrameStack`` and ``VecNormalize`` can wrap it as they wrapped the training envs."""
    from gymnasium.spaces import Box
    from stable_baselines3.common.vec_env import VecEnv

    class Feed(VecEnv):
        def __init__(self, size: int) -> None:
            super().__init__(1, Box(-np.inf, np.inf, (size,), dtype=np.float32),
                             Box(-1.0, 1.0, (1,), dtype=np.float32))
            self.obs = np.zeros((1, size), dtype=np.float32)

        def reset(self) -> np.ndarray:
            return self.obs

        def step_async(self, actions: np.ndarray) -> None:
            pass

        def step_wait(self) -> tuple:
            return self.obs, np.zeros(1, dtype=np.float32), np.zeros(1, dtype=bool), [{}]

        def close(self) -> None:
            pass

        def get_attr(self, attr_name: str, indices: Any = None) -> list:
            if attr_name == "render_mode":  # asked by VecEnv.__init__
                return [None]
            raise AttributeError(attr_name)

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            raise AttributeError(attr_name)

        def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list:
            raise AttributeError(method_name)

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            return [False]

    return Feed


class AgentPolicy:
    """Policy protocol over a saved SB3 agent (deterministic actions).

    The network sees its observations through the SB3 wrappers it was trained under, in the
    training's order (``train.algos.stacks_before_normalising``): ``VecFrameStack`` (``frame_stack``)
    and ``VecNormalize`` with the folder's saved statistics, over a one-env feed.

    Args:
        folder: the training output folder (``config.yml``, ``model.zip`` / ``best_model.zip``,
            ``vecnormalize*.json``).
        which: ``"best"`` (the evaluation callback's best model, default, falls back to the
            final one if absent) or ``"final"``.
        trust_pickle: read a legacy ``vecnormalize*.pkl`` where no ``.json`` is present
            (unpickling runs any code in it).
    """

    def __init__(self, folder: str | Path, which: str = "best", trust_pickle: bool = False) -> None:
        import torch
        from stable_baselines3.common.vec_env import VecFrameStack

        torch.set_num_threads(1)
        self.folder = Path(folder)
        model_path, self.norm = agent_files(folder, which, trust_pickle)
        self.config = load_config(folder)
        hp = self.config["hyperparams"]
        self.algo, self.env_id = self.config["algo"], self.config["env_id"]
        self.residual = hp.get("residual") if self.config.get("residual") else None
        self.control_period = float(hp.get("control_period", 0.01))
        self.which = "best" if model_path.stem == "best_model" else "final"
        self.model = load_model(model_path, self.algo, self.config)
        shape = self.model.observation_space.shape
        self.frame_stack = int(hp.get("frame_stack") or 1)  # the model sees that many observations at once
        # the statistics cover the whole stack or one observation, as in training
        stack_first = stacks_before_normalising(self.algo, self.frame_stack)
        frames = 1 if stack_first else self.frame_stack  # model inputs per entry of the statistics
        if self.norm is not None and self.norm.norm_obs \
                and self.norm.obs_mean.shape[-1] * frames != shape[-1]:
            raise ValueError(f"{self.folder}: the normalisation statistics are for observations of shape "
                             f"{self.norm.obs_mean.shape}, the model takes {shape}")
        self._feed = _feed_class()(shape[-1] // self.frame_stack)
        self._view = self._feed
        for layer in (("stack", "norm") if stack_first else ("norm", "stack")):
            if layer == "stack" and self.frame_stack > 1:
                self._view = VecFrameStack(self._view, self.frame_stack)
            elif layer == "norm" and self.norm is not None:
                self._view = self.norm.vec_normalize(self._view)
        self.name = f"{self.algo}{'-residual' if self.residual else ''}"
        self._ctrl = None
        if self.residual:
            self.rule = ResidualRule.from_config(self.residual)
            self._ctrl = NominalVoltages(nominal_controller(self.config.get("plant", "joint"),
                                                            self.residual.get("nominal")), self.rule)
        self._hold, self._k, self._a = 1, 0, 0.0
        self._step: ResidualStep | None = None
        from train.smooth import smooth_step

        self._smooth = smooth_step(hp) if not self.residual else None  # as training moved the voltage
        self.recurrent = self.algo in RECURRENT
        self._state, self._start = None, True

    def _observe(self, x: np.ndarray) -> np.ndarray:
        """The network's input for the agent's observation ``x``: stacked and normalised by SB3."""
        self._feed.obs = x.reshape(1, -1)
        view = self._view.reset() if self._start else self._view.step(np.zeros((1, 1), dtype=np.float32))[0]
        return view[0]

    def reset(self, env: Any = None) -> None:
        self._k, self._a = 0, 0.0
        self._state, self._start = None, True
        if self._smooth is not None:
            self._smooth.reset()
        env = getattr(env, "unwrapped", env)
        self.u_max = float(getattr(env, "u_max", 5.0))
        dt = float(getattr(env, "dt", 1e-3))
        self._hold = steps_per_period(f"agent {self.folder}: control_period", self.control_period, dt)
        if self._ctrl is not None:
            self._ctrl.reset(env)
            self._step = ResidualStep(self.rule, 1, self.u_max, self._hold, dt)

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        if self._step is not None:  # the nominal voltages of every env step, as in training
            u_nom, du = self._ctrl.act(obs, info)
        if self._k % self._hold == 0:
            x = obs if self._step is None else self._step.observe(obs[None], u_nom, du)[0]
            x = self._observe(x)
            if self.recurrent:  # the LSTM state carries over between agent steps
                action, self._state = self.model.predict(x, state=self._state, deterministic=True,
                                                         episode_start=np.array([self._start]))
            else:
                action, _ = self.model.predict(x, deterministic=True)
            self._start = False
            a = np.clip(np.asarray(action, dtype=float).reshape(-1), -1.0, 1.0)
            if self._smooth is not None:  # the command the rule makes of the agent's action
                a = self._smooth.act(a)
            self._a = float(a[0]) if a.size == 1 else a  # one entry per valve
            if self._step is not None:
                self._step.act(self._a)
        self._k += 1
        if self._step is not None:
            return self._step.voltage(u_nom, du)
        # RescaleAction([-1, 1] -> [-u_max, u_max]) is linear
        u = np.clip(np.asarray(self._a) * self.u_max, -self.u_max, self.u_max)
        return u.astype(np.float32).reshape(-1)
