"""``pma-gym train``: train an SB3 agent on a PMA env (``train.train.run_training``)."""

from __future__ import annotations

import argparse

from train.extra import require_train_extra


def register(subparsers: argparse._SubParsersAction) -> None:
    from train.config import ALGOS, ENV_IDS

    p = subparsers.add_parser(
        "train", help="train an SB3 or sb3-contrib agent (PPO, SAC, TD3, RecurrentPPO, TQC, CrossQ) on "
                      "domain-randomised episodes",
        description="Train an SB3 agent with the YAML hyperparameters of train/hyperparams/ALGO.yml "
                    "and save model, normalisation statistics and config to --out.",
    )
    p.add_argument("--algo", required=True, choices=ALGOS)
    p.add_argument("--env", default="pma_gym/PMAJoint-v0", choices=ENV_IDS)
    p.add_argument("--timesteps", type=int, default=None, help="budget (default: the YAML n_timesteps)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True,
                   help="output folder (e.g. out/my-agent), replaced as a whole when training completes")
    p.add_argument("--residual", action="store_true",
                   help="learn on top of the nominal flatness controller, as the YAML's 'residual' entry "
                        "sets it (train/residual.py): PPO on PMAJoint-v0 learns a weight in [0, 1] that "
                        "blends its voltage toward a faster flatness controller's (triple pole -35 1/s); "
                        "the other algorithms and envs, a correction of up to 1 V added to its voltage")
    p.add_argument("--control-period", type=float, default=None, help="agent step [s] (YAML default 0.01)")
    p.add_argument("--n-envs", type=int, default=None,
                   help="envs stepped together (default: the YAML n_envs)")
    p.add_argument("--hp", nargs="*", default=[], metavar="KEY=VALUE", help="override hyperparameters")
    p.add_argument("--hp-from", default=None, metavar="DIR",
                   help="start from the best configuration of a `pma-gym sweep` folder (--hp on top)")
    p.add_argument("--tensorboard", action="store_true", help="write TensorBoard logs to OUT/tb")
    p.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (1 measured best)")
    p.add_argument("--vec-env", default="auto", choices=("auto", "dummy", "batched"),
                   help="the batched vector env (what 'auto', the default, picks; residual agents too) or "
                        "SB3's DummyVecEnv over single envs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0)
    p.add_argument("--params", default=None, metavar="FILE",
                   help="YAML of the plant's parameters (e.g. `pma-gym identify`'s params.yaml): the base "
                        "parameters of the training and evaluation envs; a parameter the sampler "
                        "randomises is pinned to the file's value")
    p.add_argument("--max-minutes", type=float, default=None,
                   help="stop after this much wall time (> 0) and save what was trained")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from pma_gym.paramfile import load_params

    params = load_params(args.params)  # a bad file fails before torch is needed
    require_train_extra()
    from train.config import parse_overrides
    from train.train import run_training

    if args.timesteps is not None and args.timesteps <= 0:
        raise ValueError(f"--timesteps = {args.timesteps} is not allowed; it must be a positive integer")
    for flag, value in (("--n-envs", args.n_envs), ("--threads", args.threads)):
        if value is not None and value <= 0:
            raise ValueError(f"{flag} = {value} is not allowed; it must be a positive integer")
    if args.max_minutes is not None and not args.max_minutes > 0:
        raise ValueError(f"--max-minutes = {args.max_minutes:g} is not allowed; it must be > 0")
    overrides = parse_overrides(args.hp)
    if args.hp_from:  # a sweep's best trial; --hp still overrides it
        from train.sweep import hp_from, merge, nest

        overrides = merge(hp_from(args.hp_from, args.algo), nest(overrides))
    _check_hp_keys(args.algo, overrides)
    _check_hp_types(args.algo, args.env, args.residual, overrides)
    out = run_training(
        args.algo, args.env, args.out, timesteps=args.timesteps, seed=args.seed, residual=args.residual,
        control_period=args.control_period, n_envs=args.n_envs, overrides=overrides,
        tensorboard=args.tensorboard, threads=args.threads, progress_bar=not args.no_progress,
        vec_env=args.vec_env, verbose=args.verbose,
        max_wall_s=None if args.max_minutes is None else 60.0 * args.max_minutes, params=params or None,
    )
    print(f"saved to {out}")
    return 0


def _check_hp_keys(algo: str, overrides: dict) -> None:
    """--hp keys must be pipeline keys or arguments of the SB3 algorithm (one readable error)."""
    import inspect

    from train.algos import algo_class
    from train.config import PIPELINE_KEYS

    cls = algo_class(algo)
    own = {"self", "env", "policy", "seed", "verbose", "device", "tensorboard_log", "_init_setup_model"}
    valid = set(PIPELINE_KEYS) | (set(inspect.signature(cls.__init__).parameters) - own)
    unknown = sorted(set(overrides) - valid)
    if unknown:
        raise ValueError(f"--hp {unknown} unknown for {algo}; valid keys are {sorted(valid)}")


#: keys whose value may be of another kind than the default's: SB3 schedules ("lin_3e-4") and
#: train_freq as [n, "step" | "episode"]
_FLEXIBLE = {"learning_rate": (str,), "clip_range": (str,), "train_freq": (list, tuple)}


def _check_hp_types(algo: str, env_id: str, residual: bool, overrides: dict) -> None:
    """Each --hp value must be of the kind of the value it replaces (the YAML's, else SB3's default),
    so ``n_steps=abc`` fails here with its key rather than inside SB3."""
    import inspect

    from train.algos import algo_class
    from train.config import load_hyperparams

    cls = algo_class(algo)
    defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()
                if p.default is not inspect.Parameter.empty}
    defaults.update(load_hyperparams(algo, env_id, residual=residual))
    for key, value in overrides.items():
        ref = defaults.get(key)
        if isinstance(ref, bool):
            ok, kind = isinstance(value, bool), "true or false"
        elif isinstance(ref, int):
            ok, kind = isinstance(value, int) and not isinstance(value, bool), "an integer"
        elif isinstance(ref, float):
            ok, kind = isinstance(value, (int, float)) and not isinstance(value, bool), "a number"
        elif isinstance(ref, dict):
            ok, kind = isinstance(value, (dict, bool)), "a mapping such as {key: value}"
        else:
            continue
        if not ok and not isinstance(value, _FLEXIBLE.get(key, ())):
            raise ValueError(f"--hp {key}={value!r} is not allowed; {key} expects {kind} "
                             f"(default {ref!r})")
