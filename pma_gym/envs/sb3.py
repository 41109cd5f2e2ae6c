"""The batched env as a Stable-Baselines3 ``VecEnv`` (import only where SB3 is installed).

```python
from pma_gym.envs.sb3 import make_sb3_vec_env
venv = make_sb3_vec_env("pma_gym/PMAJoint-v0", n_envs=64, seed=0, scenario="random")
venv = VecNormalize(venv)  # optional
PPO("MlpPolicy", venv).learn(100_000)
```

It runs one ``PMAVectorEnv`` (``autoreset_mode="same_step"``) and gives SB3 what
``make_vec_env`` over single envs gives: actions in [-1, 1] rescaled to +-u_max with gymnasium's
own ``RescaleAction`` map (``rescale_action=False`` passes volts through), one agent step per
``control_period`` (env ``dt = control_period`` with ``substeps`` at 1 ms, as ``train.wrappers.make_env``),
``infos[i]["terminal_observation"]`` and ``"TimeLimit.truncated"`` at episode ends, and
``infos[i]["episode"] = {"r", "l", "t"}`` as SB3's ``Monitor`` writes it (so ``ep_rew_mean`` is
logged). Per-step infos carry only what SB3 reads, plus ``termination_reason`` at an end and the
keys named in ``info_keys``; the batched info of the last step is ``venv.last_info`` (without
``info_keys`` its rows of the episodes that ended hold their last step, not the reset).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.wrappers.utils import rescale_box
from stable_baselines3.common.vec_env import VecEnv

from pma_gym.envs.vector import PMAVectorEnv
from pma_gym.plants import plant_of_env_id
from pma_gym.validation import steps_per_period


class PMASB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over one batched ``PMAVectorEnv`` (see the module docstring)."""

    def __init__(
        self, venv: PMAVectorEnv, rescale_action: bool = True, info_keys: Sequence[str] = ()
    ) -> None:
        from gymnasium.vector import AutoresetMode

        if venv.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("PMASB3VecEnv needs a PMAVectorEnv with autoreset_mode='same_step'")
        self.venv = venv
        self.info_keys = tuple(info_keys)
        single_action = venv.single_action_space
        if rescale_action:
            one = np.ones(single_action.shape, dtype=single_action.dtype)
            action_space, _, self._to_volts = rescale_box(single_action, -one, one)
        else:
            action_space, self._to_volts = single_action, None
        super().__init__(venv.num_envs, venv.single_observation_space, action_space)
        self._actions: np.ndarray | None = None
        self._ep_return = np.zeros(self.num_envs)
        self._ep_len = np.zeros(self.num_envs, dtype=np.int64)
        self._t_start = time.time()
        self.last_info: dict = {}

    # ------------------------------------------------------------------ VecEnv API
    def reset(self) -> np.ndarray:
        seeds = None if all(s is None for s in self._seeds) else self._seeds
        options = self._options[0] if self._options and self._options[0] else None
        if any(o != self._options[0] for o in self._options):
            raise ValueError("PMASB3VecEnv.set_options: give one options dict for all envs (lists per key)")
        obs, info = self.venv.reset(seed=seeds, options=options)
        self.last_info = info
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        self._ep_return[:] = 0.0
        self._ep_len[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def _plant_step(self, a: np.ndarray) -> tuple:
        """One agent step of the batch for actions ``a`` (N, 1): the batched env's
        (obs, reward, terminated, truncated, info), ``final_obs`` / ``final_info`` in info at ends."""
        volts = self._to_volts(a) if self._to_volts is not None else a
        # step_wait reads final_obs and the termination reasons alone: the batched env builds no
        # more at the ends (with info_keys it merges the reset rows' info, as they are read)
        self.venv.lean_final_info = not self.info_keys
        try:
            return self.venv.step(volts)
        finally:
            self.venv.lean_final_info = False

    def step_wait(self):
        a = np.asarray(self._actions, dtype=np.float32).reshape(self.num_envs, -1)
        obs, reward, terminated, truncated, info = self._plant_step(a)
        self.last_info = info
        dones = terminated | truncated
        self._ep_return += reward
        self._ep_len += 1
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if self.info_keys:
            for key in self.info_keys:
                values = info[key]
                for i in range(self.num_envs):
                    infos[i][key] = values[i]
        if dones.any():
            final_obs = info["final_obs"]
            reasons = info["final_info"].get("termination_reason")
            elapsed = round(time.time() - self._t_start, 6)
            ix = np.flatnonzero(dones)
            # Python scalars per ended env, read once (indexing numpy arrays one by one costs more)
            cut = (truncated[ix] & ~terminated[ix]).tolist()
            why = [None] * len(ix) if reasons is None else reasons[ix].tolist()
            for i, c, r, ret, n_steps in zip(ix.tolist(), cut, why, self._ep_return[ix].tolist(),
                                             self._ep_len[ix].tolist(), strict=True):
                d = infos[i]
                d["terminal_observation"] = final_obs[i]
                d["TimeLimit.truncated"] = c
                if r is not None:
                    d["termination_reason"] = r
                d["episode"] = {"r": round(ret, 6), "l": n_steps, "t": elapsed}
                self.reset_infos[i] = {}
            self._ep_return[ix] = 0.0
            self._ep_len[ix] = 0
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        idx = self._get_indices(indices)
        if attr_name == "render_mode":
            return [None for _ in idx]
        values = self.venv.get_attr(attr_name)
        return [values[i] for i in idx]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(f"PMASB3VecEnv cannot set {attr_name!r} per env; rebuild it with new arguments")

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list:
        raise AttributeError(f"PMASB3VecEnv has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        from stable_baselines3.common.monitor import Monitor

        # episode statistics are written as Monitor writes them
        return [wrapper_class is Monitor for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]


def make_sb3_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None = 0,
    scenario: Any = None,
    control_period: float | None = None,
    env_kwargs: dict | None = None,
    rescale_action: bool = True,
    backend: str = "auto",
    info_keys: Sequence[str] = (),
    sim_dt: float = 1e-3,
) -> PMASB3VecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` plants stepped as one batch.

    Args:
        env_id: an env id of ``pma_gym.plants.PLANTS`` (its kind's batched env class is used).
        n_envs: number of plants.
        seed: env i is seeded ``seed + i`` at the first reset (as ``make_vec_env``); None: random.
        scenario: one scenario (name, ``Scenario``, ``ScenarioSampler``) or one per env.
        control_period: agent step [s]; the env steps ``dt = control_period`` with
            ``substeps = control_period / sim_dt``; None keeps ``env_kwargs``' dt (default 1 ms).
        env_kwargs: further single-env arguments (friction, valve, u_max, params, weights, ...).
        rescale_action: actions in [-1, 1] (gymnasium ``RescaleAction``), else volts.
        backend: ``PMAVectorEnv`` backend (``"auto"``, ``"numba"``, ``"numpy"``).
        info_keys: batched info keys to copy into every per-env info dict each step.
    """
    step = {} if control_period is None else {
        "dt": float(control_period), "substeps": steps_per_period("control_period", control_period, sim_dt)}
    venv = batched_env(env_id, n_envs, scenario, env_kwargs, backend=backend, **step)
    out = PMASB3VecEnv(venv, rescale_action=rescale_action, info_keys=info_keys)
    if seed is not None:
        out.seed(seed)
    return out


def batched_env(env_id: str, n_envs: int, scenario: Any, env_kwargs: dict | None,
                **step: Any) -> PMAVectorEnv:
    """The ``PMAVectorEnv`` of ``n_envs`` plants of ``env_id``'s kind for SB3 (autoreset in the
    same step): ``env_kwargs`` with ``step`` (dt, substeps, backend) over them."""
    return plant_of_env_id(env_id).vector_class()(n_envs, scenario=scenario, autoreset_mode="same_step",
                                                  **{**(env_kwargs or {}), **step})


__all__ = ["PMASB3VecEnv", "batched_env", "make_sb3_vec_env"]
