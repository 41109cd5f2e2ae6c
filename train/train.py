"""Train one SB3 agent on a PMA env and save everything ``pma-gym benchmark`` needs.

Output folder ``out``:

* ``model.zip``: the final model; ``best_model.zip``: the best on the held-out evaluation set;
* ``vecnormalize.json`` / ``vecnormalize_best.json``: observation (and reward) statistics of both
  (``train.norm``: numbers only, no pickle);
* ``config.yml``: algorithm, env id, resolved hyperparameters, seed, git revision, wall time;
* ``evaluations.npz``: the evaluation callback's log;
* ``checkpoints/``: every ``checkpoint_freq`` steps the model, its statistics (JSON) and a line
  ``steps,wall_s`` of ``progress.csv`` (``scripts/time_to_target.py`` reads them; not committed);
  ``tb/``: TensorBoard logs (not committed).
"""

from __future__ import annotations

import copy
import os
import subprocess
import time
from pathlib import Path
from typing import Any

import yaml

from pma_gym.plants import plant_of_env_id, require
from train.algos import algo_class, stacks_before_normalising
from train.config import build_algo_kwargs, load_hyperparams, split
from train.norm import save_stats


def git_revision() -> str:
    """The repository's commit (``-dirty`` with uncommitted changes); ``$PMA_GYM_GIT_REVISION`` if
    set (training from an exported snapshot of a commit), else ``unknown`` outside git."""
    if os.environ.get("PMA_GYM_GIT_REVISION"):
        return os.environ["PMA_GYM_GIT_REVISION"]
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def env_factory(env_id: str, pipe: dict, scenario: Any):
    """A zero-argument constructor of one agent env (``train.wrappers.make_env``)."""
    from train.wrappers import make_env

    def make():
        return make_env(env_id, scenario, pipe.get("control_period", 0.01), pipe.get("residual"),
                        pipe.get("env_kwargs"))

    return make


def _frame_stack(venv: Any, k: int) -> Any:
    from stable_baselines3.common.vec_env import VecFrameStack

    return VecFrameStack(venv, k)


def build_vec_env(env_id: str, pipe: dict, n_envs: int, seed: int, scenario: Any, vec_env: str = "auto"):
    """SB3 VecEnv of ``n_envs`` agent envs: "batched" (one batched vector env: ``make_sb3_vec_env``,
    or ``train.residual_vec.make_residual_vec_env`` for residual agents), "dummy" (DummyVecEnv over
    single envs with Monitor) or "auto" (batched)."""
    from stable_baselines3.common.env_util import make_vec_env

    from pma_gym.envs.sb3 import make_sb3_vec_env
    from train.residual_vec import make_residual_vec_env

    if vec_env == "auto":
        vec_env = "batched"
    if vec_env == "batched":
        if pipe.get("residual"):
            return make_residual_vec_env(env_id, n_envs, pipe["residual"], seed=seed, scenario=scenario,
                                         control_period=pipe.get("control_period", 0.01),
                                         env_kwargs=pipe.get("env_kwargs"))
        return make_sb3_vec_env(env_id=env_id, n_envs=n_envs, seed=seed, scenario=scenario,
                                control_period=pipe.get("control_period", 0.01),
                                env_kwargs=pipe.get("env_kwargs"))
    if vec_env != "dummy":
        raise ValueError(f"vec_env = {vec_env!r} is not allowed; valid are ['auto', 'dummy', 'batched']")
    return make_vec_env(env_factory(env_id, pipe, scenario), n_envs=n_envs, seed=seed)


#: the training sampler's range (a ``RandomScenario`` field) of each parameter it draws per episode
SAMPLED_RANGES = {"ms": "mass", "ps": "ps", "T": "T", "zdot_thr": "zdot_thr", "F_thr": "F_thr"}


def with_plant_params(hp: dict[str, Any], params: dict[str, float]) -> dict[str, Any]:
    """Hyperparameters ``hp`` training on a plant with ``params`` (a ``--params`` file, e.g. the
    ``params.yaml`` of ``pma-gym identify``).

    The training and evaluation envs take ``params`` as their base parameters (``env_kwargs``);
    a parameter the training sampler draws per episode (mass, ps, T, zdot_thr, F_thr) has its
    range pinned to the given value (the rest keep their domain randomisation); a residual agent's
    nominal controller believes ``params`` (its own nominal values for the others).
    """
    hp = copy.deepcopy(hp)
    kw = dict(hp.get("env_kwargs") or {})
    kw["params"] = {**(kw.get("params") or {}), **params}
    hp["env_kwargs"] = kw
    scenario = dict(hp.get("scenario") or {})
    for name, field in SAMPLED_RANGES.items():
        if name in params:
            scenario[field] = [float(params[name]), float(params[name])]
    hp["scenario"] = scenario
    if hp.get("residual"):
        residual = dict(hp["residual"])
        residual["nominal"] = {**(residual.get("nominal") or {}), **params}
        hp["residual"] = residual
    return hp


def run_training(algo: str, env_id: str, out: str | Path, **options: Any) -> Path:
    """Train into ``out`` (``train_into``'s ``options``); ``out`` appears only once training and
    saving are done, replacing a previous training output there as a whole (``pma_gym.output``).
    Returns ``out``."""
    from pma_gym.output import atomic_output_dir

    owned = ("model.zip", "best_model.zip", "vecnormalize*", "evaluations.npz", "checkpoints", "tb")
    with atomic_output_dir(out, "config.yml", owned) as tmp:
        train_into(algo, env_id, tmp, **options)
    return Path(out)


def train_into(
    algo: str,
    env_id: str,
    out: str | Path,
    timesteps: int | None = None,
    seed: int = 0,
    residual: bool = False,
    control_period: float | None = None,
    n_envs: int | None = None,
    overrides: dict[str, Any] | None = None,
    tensorboard: bool = False,
    threads: int = 1,
    progress_bar: bool = True,
    vec_env: str = "auto",
    verbose: int = 0,
    max_wall_s: float | None = None,
    after_eval: Any = None,
    params: dict[str, float] | None = None,
) -> Path:
    """Train ``algo`` on ``env_id`` with the YAML hyperparameters and save to the folder ``out``.

    ``max_wall_s`` stops the training early once that much wall time has passed (the budget then
    ends at ``timesteps_done`` in ``config.yml``). ``after_eval``: an SB3 callback run after each
    evaluation (its ``parent`` is the ``EvalCallback``; ``pma-gym sweep`` reports to Ray Tune there).
    ``params``: the plant's parameters (``with_plant_params``; recorded in the hyperparameters).
    """
    import torch
    from stable_baselines3.common.callbacks import CallbackList

    from train.callbacks import Checkpoint, WallClock, normalisation_of

    torch.set_num_threads(int(threads))
    hp = resolve_hyperparams(algo, env_id, residual, overrides, control_period, n_envs, timesteps, params)
    pipe, algo_kw = split(hp)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plant = plant_of_env_id(env_id).name
    n_envs = int(pipe.get("n_envs", 1))
    venv, eval_env, held_out, vec_class = build_envs(algo, env_id, pipe, algo_kw, n_envs, seed, vec_env)
    kwargs = build_algo_kwargs(algo_kw, venv.action_space.shape[0], pipe)
    model = algo_class(algo)(pipe.get("policy", "MlpPolicy"), venv, seed=seed, verbose=verbose, device="cpu",
                             tensorboard_log=str(out / "tb") if tensorboard else None, **kwargs)
    vnorm = normalisation_of(venv)
    from train.warm_start import warm_start

    warm_start(model, vnorm, pipe.get("init_from"))  # fine-tuning a trained agent
    eval_cb = eval_callback(eval_env, held_out, pipe, n_envs, vnorm, out, after_eval)
    config = {
        "algo": algo, "env_id": env_id, "seed": int(seed), "residual": bool(residual),
        "hyperparams": hp, "git_revision": git_revision(), "torch_threads": int(threads),
        "vec_env": vec_env, "vec_env_class": vec_class, "plant": plant, "max_wall_s": max_wall_s,
    }
    (out / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
    t0, cpu0 = time.time(), time.process_time()
    every = max(1, int(pipe.get("checkpoint_freq", 50_000)) // n_envs)
    callbacks = CallbackList([eval_cb, Checkpoint(every, out / "checkpoints", algo, vnorm, t0),
                              WallClock(max_wall_s, t0)])
    model.learn(total_timesteps=int(pipe["n_timesteps"]), callback=callbacks, progress_bar=progress_bar)
    wall, cpu = time.time() - t0, time.process_time() - cpu0
    save_model(model, vnorm, out)
    config.update(wall_time_s=round(wall, 1), cpu_time_s=round(cpu, 1),
                  timesteps_done=int(model.num_timesteps), best_mean_reward=float(eval_cb.best_mean_reward),
                  cpu_count=os.cpu_count())
    (out / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
    venv.close()
    eval_env.close()
    return out


def resolve_hyperparams(algo: str, env_id: str, residual: bool, overrides: dict[str, Any] | None,
                        control_period: float | None, n_envs: int | None, timesteps: int | None,
                        params: dict[str, float] | None) -> dict[str, Any]:
    """The YAML hyperparameters of ``algo`` on ``env_id`` with ``train_into``'s options applied."""
    over = dict(overrides or {})
    if control_period is not None:
        over["control_period"] = float(control_period)
    if n_envs is not None:
        over["n_envs"] = int(n_envs)
    if timesteps is not None:
        over["n_timesteps"] = int(timesteps)
    if params:  # its fields and the pinned sampler ranges are a single muscle's
        require(plant_of_env_id(env_id), "one_muscle", "--params (a one-muscle parameter file)")
    hp = load_hyperparams(algo, env_id, over, residual=residual)
    return with_plant_params(hp, params) if params else hp


def build_envs(algo: str, env_id: str, pipe: dict, algo_kw: dict, n_envs: int, seed: int,
               vec_env: str) -> tuple[Any, Any, Any, str]:
    """The training env (``n_envs`` on the plant kind's training sampler), the evaluation env (the
    held-out episodes, drawn once from that sampler), both frame-stacked and normalised as ``pipe``
    says, the held-out set and the class name ``vec_env`` resolved to."""
    from stable_baselines3.common.env_util import make_vec_env

    kind = plant_of_env_id(env_id)
    sampler = kind.training_sampler(pipe.get("scenario"))
    venv = build_vec_env(env_id, pipe, n_envs, seed, sampler, vec_env)
    vec_class = type(venv).__name__  # what "auto" resolved to
    held_out = kind.evaluation_set(sampler, int(pipe.get("eval_episodes", 8)),
                                   int(pipe.get("eval_seed", 12345)))
    eval_env = make_vec_env(env_factory(env_id, pipe, held_out), n_envs=1, seed=seed + 10_000)
    from train.smooth import smooth_envs  # a smooth-voltage action under the stack and statistics

    venv, eval_env = smooth_envs(pipe, venv, eval_env)
    venv, eval_env = stack_and_normalise(algo, pipe, algo_kw, venv, eval_env)
    return venv, eval_env, held_out, vec_class


def stack_and_normalise(algo: str, pipe: dict, algo_kw: dict, venv: Any, eval_env: Any) -> tuple[Any, Any]:
    """The frame stack (the last K observations: memory for an MLP policy), under or over the
    normalisation as ``stacks_before_normalising`` says, on the training and evaluation envs."""
    from stable_baselines3.common.vec_env import VecNormalize

    norm = pipe.get("normalize")
    stack = int(pipe.get("frame_stack") or 0)
    stack_first = stacks_before_normalising(algo, stack)
    if stack_first:
        venv, eval_env = _frame_stack(venv, stack), _frame_stack(eval_env, stack)
    if norm:
        norm = dict(norm) if isinstance(norm, dict) else {}
        gamma = algo_kw.get("gamma", 0.99)
        venv = VecNormalize(venv, gamma=gamma, **norm)
        eval_env = VecNormalize(eval_env, gamma=gamma, training=False, norm_obs=norm.get("norm_obs", True),
                                norm_reward=False)
    if stack > 0 and not stack_first:
        venv, eval_env = _frame_stack(venv, stack), _frame_stack(eval_env, stack)
    return venv, eval_env


def eval_callback(eval_env: Any, held_out: Any, pipe: dict, n_envs: int, vnorm: Any, out: Path,
                  after_eval: Any) -> Any:
    """SB3's ``EvalCallback`` on the held-out episodes, saving the best model and its statistics."""
    from stable_baselines3.common.callbacks import EvalCallback

    from train.callbacks import SaveNorm

    freq = max(1, int(pipe.get("eval_freq", 10_000)) // n_envs)
    return EvalCallback(eval_env, callback_on_new_best=SaveNorm(vnorm, out / "vecnormalize_best.json"),
                        callback_after_eval=after_eval, n_eval_episodes=len(held_out.scenarios),
                        eval_freq=freq, log_path=str(out), best_model_save_path=str(out),
                        deterministic=True, verbose=0)


def save_model(model: Any, vnorm: Any, out: Path) -> None:
    """The final model and, for a normalised env, its statistics (JSON)."""
    from stable_baselines3.common.vec_env import VecNormalize

    model.save(str(out / "model.zip"))
    if isinstance(vnorm, VecNormalize):
        save_stats(vnorm, out / "vecnormalize.json")
