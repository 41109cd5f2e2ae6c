"""Sweeps as Ray Tune trials: hyperparameter searches, seed sweeps and tuned baselines.

Kinds:

* ``hp``: Optuna's TPE sampler (Ray Tune's ``OptunaSearch``) proposes hyperparameters from the
  space of ``train/hyperparams/sweep.yml``; each trial is one ``pma-gym train`` run that reports
  its evaluation reward to Tune after every evaluation, and Tune's ``ASHAScheduler`` (asynchronous
  successive halving, the rule of Optuna's ``SuccessiveHalvingPruner``) stops the weak ones early.
* ``seeds``: one configuration, a grid over training seeds, one trial per seed.
* ``baseline``: Optuna proposes a flatness controller's triple pole or the PID's gain factors,
  each trial runs the controller (optionally held at ``--control-period``) on the agents' evaluation
  episodes (random episodes, never the benchmark's; on the env settings of ``--hp env_kwargs=...``,
  e.g. a rig's) and reports the mean RMS error for t >= 0.5 s, with 1 rad for an episode that
  leaves the working range.

Ray starts embedded (``ray.init(num_cpus=...)``) unless ``address`` names a running cluster.

The folder (default ``out/sweeps/NAME``) holds ``trials.csv`` (one row per trial: its settings
and last and best metric), ``best.yml`` (the best trial's configuration: ``pma-gym train --hp-from
DIR`` and ``pma-gym benchmark --baselines DIR`` read it), ``curves/<trial>.csv`` (each trial's
reports), ``trials/<trial>/`` (each training's output folder, which ``pma-gym benchmark --agent DIR``
runs) and ``ray/`` (Tune's own records).
"""

from __future__ import annotations

import copy
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from train.config import HYPERPARAMS, parse_overrides

KINDS = ("hp", "seeds", "baseline")
SPACES = HYPERPARAMS / "sweep.yml"
ROOT = Path(__file__).resolve().parent.parent
TERMINATED_RMS = 1.0  # rad: an episode that leaves the working range scores this in a baseline sweep
DISTRIBUTIONS = ("loguniform", "uniform", "int", "choice")


def load_space(name: str, path: str | Path | None = None) -> dict[str, dict]:
    """The search space of ``name`` (an algorithm or a baseline) from ``path`` (default
    ``train/hyperparams/sweep.yml``; a file with a top-level ``name`` key or a flat table)."""
    path = Path(path) if path else SPACES
    if not path.is_file():
        raise FileNotFoundError(f"search space file {str(path)!r} not found")
    table = yaml.safe_load(path.read_text()) or {}
    space = table.get(name, table if path != SPACES else None)
    if not isinstance(space, dict) or not space:
        raise ValueError(f"{path} has no search space for {name!r}; has {sorted(table)}")
    for key, dist in space.items():
        if not (isinstance(dist, dict) and len(dist) == 1 and next(iter(dist)) in DISTRIBUTIONS):
            raise ValueError(f"search space entry {key}: {dist!r} is not allowed; write one of "
                             f"{list(DISTRIBUTIONS)}, e.g. {{loguniform: [1.0e-4, 1.0e-3]}}")
    return space


def tune_space(space: dict[str, dict]) -> dict[str, Any]:
    """YAML distributions -> Ray Tune search-space objects."""
    from ray import tune

    out = {}
    for key, dist in space.items():
        (kind, arg), = dist.items()
        if kind == "choice":
            out[key] = tune.choice(list(arg))
        else:
            lo, hi = (float(v) for v in arg)
            if not lo < hi:
                raise ValueError(f"search space entry {key}: low {lo} must be below high {hi}")
            out[key] = {"loguniform": tune.loguniform, "uniform": tune.uniform,
                        "int": lambda a, b: tune.randint(int(a), int(b) + 1)}[kind](lo, hi)
    return out


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """``{"env_kwargs.rate_weight": 0.1}`` -> ``{"env_kwargs": {"rate_weight": 0.1}}``."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        *parents, leaf = key.split(".")
        d = out
        for p in parents:
            d = d.setdefault(p, {})
        d[leaf] = value
    return out


def merge(base: dict, extra: dict) -> dict:
    """``base`` updated by ``extra``, mappings merged key by key (so a dotted key keeps the rest)."""
    out = copy.deepcopy(base)
    for k, v in extra.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def load_best(folder: str | Path) -> dict[str, Any]:
    """``best.yml`` of a sweep folder (``FileNotFoundError`` naming it where absent)."""
    path = Path(folder) / "best.yml"
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: {str(folder)!r} is not a finished `pma-gym sweep` folder")
    best = yaml.safe_load(path.read_text()) or {}
    if best.get("kind") not in KINDS:
        raise ValueError(f"{path} names no sweep kind; it is not a `pma-gym sweep` folder")
    return best


def hp_from(folder: str | Path, algo: str) -> dict[str, Any]:
    """The hyperparameter overrides of a sweep's best trial, for ``pma-gym train --hp-from``."""
    best = load_best(folder)
    if best["kind"] == "baseline":
        raise ValueError(f"{folder!r} is a baseline sweep; it has no agent hyperparameters")
    if best["algo"] != algo:
        raise ValueError(f"{folder!r} swept --algo {best['algo']}, not {algo}")
    return dict(best["overrides"])


# ------------------------------------------------------------------ trials (run inside Ray workers)


def _trial_name(prefix: str, config: dict) -> str:
    from ray import tune

    if "seed" in config and len(config) == 1:
        return f"{prefix}-seed{config['seed']}"
    return f"{prefix}-{tune.get_context().get_trial_id()}"


def agent_trial(config: dict, fixed: dict) -> None:
    """One training run; reports ``eval_reward`` (and ``timesteps``) to Tune after each evaluation."""
    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    from train.train import train_into

    config = dict(config)
    seed = int(config.pop("seed", fixed["seed"]))
    overrides = merge(fixed["overrides"], nest(config))
    out = Path(fixed["folder"]) / "trials" / _trial_name(fixed["name"], {"seed": seed} if not config
                                                         else config)

    reports = []

    class Report(BaseCallback):
        def _on_step(self) -> bool:
            ev = self.parent
            reports.append(self.num_timesteps)
            tune.report({"eval_reward": float(ev.last_mean_reward), "timesteps": int(self.num_timesteps),
                         "best_eval_reward": float(ev.best_mean_reward), "seed": seed,
                         "trial_dir": str(out)})
            return True

    # straight into the trial's folder: a trial the scheduler stops keeps what it saved so far
    out.mkdir(parents=True, exist_ok=True)
    train_into(fixed["algo"], fixed["env_id"], out, timesteps=fixed["timesteps"], seed=seed,
                 residual=fixed["residual"], overrides=overrides, progress_bar=False,
                 vec_env=fixed["vec_env"], max_wall_s=fixed["max_wall_s"], after_eval=Report())
    if not reports:  # Tune needs the metric from every trial: this one ends as a failed trial
        raise RuntimeError(f"trial {out.name} ended before its first evaluation (eval_freq "
                           f"{overrides.get('eval_freq', 'from the YAML')} steps; the wall-clock budget "
                           f"{fixed['max_wall_s']} s or the step budget ran out first): raise --max-minutes "
                           "or --timesteps, or lower eval_freq")


def baseline_settings(base: str, config: dict) -> dict:
    """Sampled values -> the controller's settings (``poles`` or ``gains``)."""
    if base in ("pid", "rig-pid"):
        from baselines.pid import DEFAULT_GAINS

        # factors on the PID's gains for the rig PID too: its search starts where the PID's is
        factors = [float(config.get(k, 1.0)) for k in ("kp", "ki", "kd", "kp_p")]
        return {"gains": [g * f for g, f in zip(DEFAULT_GAINS["joint"], factors, strict=True)]}
    return {"poles": [float(config.get("pole", -25.0))] * 3}


def evaluate_baseline(base: str, settings: dict, control_period: float | None, episodes: list,
                      env_kwargs: dict | None = None) -> dict:
    """Mean RMS error (t >= 0.5 s; ``TERMINATED_RMS`` for an early end) over ``episodes`` (on the
    env with ``env_kwargs``, e.g. a rig's sensors and valve dynamics)."""
    from baselines.specs import BaselineConfig, build
    from pma_gym.evaluation import run_one

    cfg = BaselineConfig(base, control_period, tuple(settings["poles"]) if "poles" in settings else None,
                         tuple(settings["gains"]) if "gains" in settings else None)
    rms, ends = [], 0
    for i, sc in enumerate(episodes):
        row, _ = run_one(build(cfg, sc), sc, seed=i, env_kwargs=env_kwargs)
        ends += int(row["terminated"])
        v = TERMINATED_RMS if row["terminated"] or not math.isfinite(row["rms_error_from_0.5s"]) \
            else row["rms_error_from_0.5s"]
        rms.append(v)
    return {"rms": sum(rms) / len(rms), "terminated": ends / len(episodes)}


def baseline_trial(config: dict, fixed: dict) -> None:
    from ray import tune

    from pma_gym.scenarios import eval_scenarios, make_sampler

    episodes = eval_scenarios(make_sampler("joint", fixed["scenario"]), fixed["episodes"], fixed["eval_seed"])
    settings = baseline_settings(fixed["base"], config)
    res = evaluate_baseline(fixed["base"], settings, fixed["control_period"], episodes, fixed["env_kwargs"])
    text = yaml.safe_dump(settings, default_flow_style=True).strip()
    tune.report({**res, "timesteps": 1, "settings": text})


# ------------------------------------------------------------------ the sweep (driver)


def run_sweep(
    kind: str,
    name: str,
    out: str | Path | None = None,
    algo: str = "ppo",
    env_id: str = "pma_gym/PMAJoint-v0",
    residual: bool = False,
    baseline: str = "flatness-nominal",
    control_period: float | None = None,
    trials: int = 8,
    seeds: list[int] | None = None,
    timesteps: int = 1_000_000,
    max_minutes: float | None = None,
    grace: int | None = None,
    overrides: dict | None = None,
    hp_from_dir: str | None = None,
    space_file: str | None = None,
    episodes: int = 8,
    num_cpus: int = 2,
    concurrent: int | None = None,
    address: str | None = None,
    vec_env: str = "auto",
    sampler_seed: int = 0,
    verbose: int = 1,
) -> Path:
    """Run a sweep (see the module docstring) and write its folder; returns the folder."""
    from ray import tune

    check_counts(kind, trials=trials, timesteps=timesteps, num_cpus=num_cpus, episodes=episodes)
    folder = sweep_folder(out, name)
    base_over = merge(hp_from(hp_from_dir, algo) if hp_from_dir else {}, nest(overrides or {}))
    fixed: dict[str, Any] = {"name": name, "folder": str(folder), "seed": (seeds or [0])[0]}
    if kind == "baseline":
        plan = baseline_plan(fixed, baseline, control_period, env_id, episodes, space_file, base_over)
    else:
        plan = agent_plan(fixed, kind, algo, env_id, residual, base_over, timesteps, vec_env, max_minutes,
                          seeds, space_file)
    search, scheduler, samples = search_and_scheduler(kind, plan, trials, timesteps, grace, sampler_seed)
    start_ray(address, num_cpus, verbose)
    t0 = time.time()
    tuner = tune.Tuner(
        tune.with_resources(tune.with_parameters(plan.trainable, fixed=plan.fixed), {"cpu": 1}),
        param_space=plan.param_space,
        tune_config=tune.TuneConfig(metric=plan.metric, mode=plan.mode, search_alg=search,
                                    scheduler=scheduler, num_samples=samples,
                                    max_concurrent_trials=concurrent or num_cpus),
        run_config=tune.RunConfig(name="ray", storage_path=str(folder), verbose=verbose),
    )
    grid = tuner.fit()
    wall = time.time() - t0
    return write_results(folder, grid, kind, plan.metric, plan.mode, plan.fixed, base_over, wall)


class Plan(NamedTuple):
    """What Tune runs: the trainable, its fixed settings, the sampled space and the metric to optimise."""

    fixed: dict[str, Any]
    metric: str
    mode: str
    trainable: Callable[[dict, dict], None]
    param_space: dict[str, Any]


def check_counts(kind: str, **counts: Any) -> None:
    """``kind`` one of ``KINDS`` and each count an integer >= 1 (ValueError naming the bad one)."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r} is not allowed; valid values are {list(KINDS)}")
    for label, v in counts.items():
        if not (isinstance(v, int) and v >= 1):
            raise ValueError(f"{label} = {v!r} is not allowed; it must be an integer >= 1")


def sweep_folder(out: str | Path | None, name: str) -> Path:
    """The sweep's folder (default ``out/sweeps/NAME``), made; one that holds a sweep is refused."""
    folder = Path(out or Path("out") / "sweeps" / name).resolve()
    if (folder / "trials.csv").exists():
        raise ValueError(f"sweep folder {str(folder)!r} already holds a sweep; name another --out or --name")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def baseline_plan(fixed: dict[str, Any], baseline: str, control_period: float | None, env_id: str,
                  episodes: int, space_file: str | None, overrides: dict | None = None) -> Plan:
    """A baseline sweep: the controller on the agents' evaluation episodes, minimising the RMS error;
    of the overrides (``--hp``) only ``env_kwargs``, the evaluation env's settings (e.g. a rig's)."""
    from baselines.specs import BASES, BaselineConfig
    from train.config import load_hyperparams

    if baseline not in BASES:
        raise ValueError(f"baseline = {baseline!r} is not allowed; valid values are {list(BASES)}")
    BaselineConfig(baseline, control_period)  # checks the period
    other = sorted(set(overrides or {}) - {"env_kwargs"})
    if other:
        raise ValueError(f"--hp {other} is not allowed in a baseline sweep; only env_kwargs (the "
                         "evaluation env's settings, e.g. 'env_kwargs={sensors: realistic}')")
    env_kwargs = dict((overrides or {}).get("env_kwargs") or {})
    hp = load_hyperparams("ppo", env_id)  # the agents' training ranges -> their evaluation episodes
    fixed = {**fixed, "base": baseline, "control_period": control_period, "episodes": episodes,
             "scenario": hp.get("scenario"), "eval_seed": int(hp.get("eval_seed", 12345)),
             "env_kwargs": env_kwargs}
    return Plan(fixed, "rms", "min", baseline_trial, tune_space(load_space(baseline, space_file)))


def agent_plan(fixed: dict[str, Any], kind: str, algo: str, env_id: str, residual: bool, base_over: dict,
               timesteps: int, vec_env: str, max_minutes: float | None, seeds: list[int] | None,
               space_file: str | None) -> Plan:
    """An agent sweep (``hp`` or ``seeds``): training runs, maximising the evaluation reward."""
    from ray import tune

    from train.config import load_hyperparams

    load_hyperparams(algo, env_id, nest(base_over), residual=residual)  # fails early on bad names
    fixed = {**fixed, "algo": algo, "env_id": env_id, "residual": residual, "overrides": nest(base_over),
             "timesteps": timesteps, "vec_env": vec_env,
             "max_wall_s": None if max_minutes is None else 60.0 * max_minutes}
    if kind == "seeds":
        if not seeds:
            raise ValueError("a seed sweep needs --seeds, e.g. --seeds 0 1 2 3 4")
        space = {"seed": tune.grid_search([int(s) for s in seeds])}
    else:
        space = tune_space(load_space(algo, space_file))
    return Plan(fixed, "eval_reward", "max", agent_trial, space)


def search_and_scheduler(kind: str, plan: Plan, trials: int, timesteps: int, grace: int | None,
                         sampler_seed: int) -> tuple[Any, Any, int]:
    """Tune's search algorithm (Optuna for ``hp`` and ``baseline``), scheduler (ASHA for ``hp``) and
    number of samples."""
    from ray.tune.schedulers import ASHAScheduler, FIFOScheduler
    from ray.tune.search.optuna import OptunaSearch

    search, scheduler, samples = None, FIFOScheduler(), trials
    if kind in ("hp", "baseline"):
        search = OptunaSearch(metric=plan.metric, mode=plan.mode, seed=sampler_seed)
    if kind == "hp":
        # max_t past the budget: a trial that reaches its budget finishes (saves model.zip) instead
        # of being stopped at its last report; one ASHA stops at a rung keeps its best model
        scheduler = ASHAScheduler(time_attr="timesteps", max_t=timesteps + 1, reduction_factor=2,
                                  grace_period=grace or max(1, timesteps // 4))
    if kind == "seeds":
        samples = 1  # the grid gives one trial per seed
    return search, scheduler, samples


def start_ray(address: str | None, num_cpus: int, verbose: int) -> None:
    """Join the cluster at ``address``, or start Ray embedded with ``num_cpus`` (unless it runs)."""
    import ray

    if ray.is_initialized():
        return
    if address:
        # the cluster's nodes run this checkout's code: Ray ships it as the job's working dir
        ray.init(address=address, runtime_env={"working_dir": str(ROOT),
                                               "excludes": ["out/", "results/", ".git/", "docs/"]})
        return
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    # Ray runs its workers niced (19 measured here): on a busy machine the trials would get
    # only the CPU left over, and a wall-clock budget would end them early. They run at the
    # priority of this process unless RAY_worker_niceness says otherwise.
    os.environ.setdefault("RAY_worker_niceness", "0")
    ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=verbose > 1,
             runtime_env={"env_vars": {"PYTHONPATH": path, "MPLBACKEND": "Agg"}})


def write_results(folder: Path, grid: Any, kind: str, metric: str, mode: str, fixed: dict,
                  base_over: dict, wall: float) -> Path:
    """trials.csv, curves/*.csv and best.yml from Tune's ``ResultGrid``."""
    import csv

    curves = folder / "curves"
    curves.mkdir(exist_ok=True)
    rows = []
    for res in grid:
        if res.metrics is None or metric not in (res.metrics or {}):
            lines = [line for line in str(res.error).splitlines() if line.strip()]
            rows.append({"trial": res.path and Path(res.path).name,  # the exception's own line
                         "error": (lines[-1] if lines else "")[:300]})
            continue
        df = res.metrics_dataframe
        values = df[metric].astype(float)
        best_val = values.max() if mode == "max" else values.min()
        trial = Path(res.metrics.get("trial_dir", res.path)).name if kind != "baseline" \
            else res.metrics["trial_id"]
        keep = [c for c in ("timesteps", metric, "best_eval_reward", "terminated", "time_total_s")
                if c in df.columns]
        df[keep].to_csv(curves / f"{trial}.csv", index=False)
        row = {"trial": trial, **{f"config/{k}": v for k, v in res.config.items()},
               f"last_{metric}": float(values.iloc[-1]), f"best_{metric}": float(best_val),
               "reports": len(df), "timesteps": int(res.metrics.get("timesteps", 0)),
               "wall_s": round(float(res.metrics.get("time_total_s", math.nan)), 1)}
        if kind == "baseline":
            row.update(settings=res.metrics["settings"], terminated=res.metrics["terminated"])
        rows.append(row)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(folder / "trials.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    ok = [r for r in rows if f"best_{metric}" in r]
    if not ok:
        why = next((r["error"] for r in rows if r.get("error") and r["error"] != "None"), "")
        raise ValueError(f"no trial of the sweep in {folder} reported {metric!r}; see {folder}/ray"
                         + (f"; the first error: {why}" if why else ""))
    best = (max if mode == "max" else min)(ok, key=lambda r: r[f"best_{metric}"])
    config = {k[len("config/"):]: v for k, v in best.items() if k.startswith("config/")}
    out: dict[str, Any] = {"kind": kind, "metric": metric, "mode": mode, "value": best[f"best_{metric}"],
                           "trial": best["trial"], "trials": len(rows), "wall_time_s": round(wall, 1)}
    if kind == "baseline":
        out["baseline"] = {"base": fixed["base"], "control_period": fixed["control_period"],
                           **yaml.safe_load(best["settings"])}
        out["evaluation"] = {"episodes": fixed["episodes"], "eval_seed": fixed["eval_seed"],
                             **({"env_kwargs": fixed["env_kwargs"]} if fixed["env_kwargs"] else {})}
    else:
        seed = config.pop("seed", fixed["seed"])
        out.update(algo=fixed["algo"], env_id=fixed["env_id"], residual=fixed["residual"], seed=int(seed),
                   timesteps=fixed["timesteps"],
                   overrides=_plain(merge(nest(base_over), nest(config))))
    (folder / "best.yml").write_text(yaml.safe_dump(_plain(out), sort_keys=False))
    return folder


def _plain(x: Any) -> Any:
    """numpy scalars -> Python numbers (for YAML)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if hasattr(x, "item"):
        return x.item()
    return x


# ------------------------------------------------------------------ command line


def register(subparsers: Any) -> None:
    from train.config import ALGOS, ENV_IDS

    p = subparsers.add_parser(
        "sweep", help="hyperparameter searches, seed sweeps and baseline tuning as Ray Tune trials",
        description="Run trials on Ray Tune (embedded on this machine, or --address a cluster) and save "
                    "trials.csv, best.yml, per-trial curves and each trial's output to --out.",
    )
    p.add_argument("--kind", required=True, choices=KINDS,
                   help="hp: Optuna sampler + ASHA; seeds: one config, a grid of seeds; baseline: tune a "
                        "controller's poles / gains")
    p.add_argument("--name", required=True, help="sweep name (trial labels start with it)")
    p.add_argument("--out", default=None, help="folder (default out/sweeps/NAME)")
    p.add_argument("--algo", default="ppo", choices=ALGOS)
    p.add_argument("--env", default="pma_gym/PMAJoint-v0", choices=ENV_IDS)
    p.add_argument("--residual", action="store_true",
                   help="residual agents (as `pma-gym train --residual`)")
    p.add_argument("--baseline", default="flatness-nominal", help="kind baseline: the controller to tune")
    p.add_argument("--control-period", type=float, default=None,
                   help="kind baseline: hold the controller's voltage this long [s] (e.g. 0.01)")
    p.add_argument("--trials", type=int, default=8,
                   help="kinds hp and baseline: number of trials (default 8)")
    p.add_argument("--seeds", nargs="*", type=int, default=None, help="kind seeds: the training seeds")
    p.add_argument("--timesteps", type=int, default=1_000_000,
                   help="training budget per trial (default 1000000)")
    p.add_argument("--max-minutes", type=float, default=None, help="wall-clock budget per trial")
    p.add_argument("--grace", type=int, default=None,
                   help="kind hp: steps before ASHA may stop a trial (default timesteps / 4)")
    p.add_argument("--hp", nargs="*", default=[], metavar="KEY=VALUE",
                   help="fixed overrides of every trial (kind baseline: only env_kwargs=..., the evaluation "
                        "env's settings, e.g. a rig's sensors and valve_dynamics)")
    p.add_argument("--hp-from", default=None, metavar="DIR", help="start from a sweep's best configuration")
    p.add_argument("--space", default=None, help="search space YAML (default train/hyperparams/sweep.yml)")
    p.add_argument("--episodes", type=int, default=8, help="kind baseline: evaluation episodes (default 8)")
    p.add_argument("--num-cpus", type=int, default=2, help="embedded Ray: CPUs (one per trial; default 2)")
    p.add_argument("--concurrent", type=int, default=None, help="trials at once (default --num-cpus)")
    p.add_argument("--address", default=None,
                   help="join a running Ray cluster (e.g. auto or ray://HOST:10001) instead of starting one")
    p.add_argument("--vec-env", default="auto", choices=("auto", "dummy", "batched"))
    p.add_argument("--sampler-seed", type=int, default=0, help="Optuna sampler seed")
    p.add_argument("--verbose", type=int, default=1, help="Tune's progress output (0-3)")
    p.set_defaults(func=_run)


def _run(args: Any) -> int:
    import importlib.util

    from train.extra import require_train_extra

    missing = [m for m in ("ray", "optuna") if importlib.util.find_spec(m) is None]
    if missing:
        raise ModuleNotFoundError(f"{missing} not installed; sweeps need the sweep extra: "
                                  "pip install 'pma-gym[train,sweep]'")
    if args.kind != "baseline":
        require_train_extra()
    folder = run_sweep(
        args.kind, args.name, args.out, algo=args.algo, env_id=args.env, residual=args.residual,
        baseline=args.baseline, control_period=args.control_period, trials=args.trials, seeds=args.seeds,
        timesteps=args.timesteps, max_minutes=args.max_minutes, grace=args.grace,
        overrides=parse_overrides(args.hp), hp_from_dir=args.hp_from, space_file=args.space,
        episodes=args.episodes, num_cpus=args.num_cpus, concurrent=args.concurrent, address=args.address,
        vec_env=args.vec_env, sampler_seed=args.sampler_seed, verbose=args.verbose,
    )
    best = yaml.safe_load((folder / "best.yml").read_text())
    print(f"best trial {best['trial']}: {best['metric']} = {best['value']:.4g}; wrote {folder}/trials.csv, "
          "best.yml, curves/")
    return 0
