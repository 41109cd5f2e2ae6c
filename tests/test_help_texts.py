"""The help texts say what the defaults do: ``train --residual`` against the YAML's rules."""

from __future__ import annotations

import argparse

from pma_gym.apps.cli import build_parser


def _help(command: str) -> str:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return " ".join(sub.choices[command].format_help().split())


def test_train_residual_help_describes_the_yaml_default_rules():
    from train.config import ALGOS, RESIDUAL_ENV_IDS, load_hyperparams

    text = _help("train")
    rules = {(a, e): load_hyperparams(a, e, residual=True)["residual"]
             for a in ALGOS for e in RESIDUAL_ENV_IDS}
    blend = [k for k, r in rules.items() if r.get("basis") is not None]
    assert blend == [("ppo", "pma_gym/PMAJoint-v0")]  # the one blend, as the help says
    assert "PPO on PMAJoint-v0 learns a weight in [0, 1] that blends" in text
    assert f"triple pole {rules[blend[0]]['basis']:g} 1/s" in text
    direct = {r["scale"] for k, r in rules.items() if k not in blend and r.get("rate") is None}
    assert len(direct) == 1 and f"a correction of up to {direct.pop():g} V added" in text
    assert "a correction added to the nominal flatness controller's voltage" not in text


def test_identify_help_gives_the_default_fit_list():
    text = _help("identify")
    default = build_parser().parse_args(["identify", "x.csv"]).fit
    assert f"(default {default})" in text


def test_antagonist_help_names_its_runs_and_defaults():
    text = _help("antagonist")
    args = build_parser().parse_args(["antagonist"])
    assert f"(default {args.out})" in text and f"(default {args.valve})" in text
    assert f"default {args.runs})" in text and "angle-first rule" in text
    assert "Exits 1 if a check fails" in text
