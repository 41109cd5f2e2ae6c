"""The command-line tools exit non-zero with one readable line, no traceback, on bad arguments
or a missing model folder. Each case runs the real entry point in a subprocess; none
gets far enough to simulate or train."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pma_gym(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pma_gym", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["reproduce", "--only", "nonsense"], ["pma-gym reproduce: error:", "'nonsense'", "thesis-2"]),
        (["reproduce", "--only", "99"], ["pma-gym reproduce: error:", "'99'", "thesis-15"]),
        (["reproduce", "--jobs", "-3", "--only", "2"], ["pma-gym reproduce: error:", "-3"]),
        (["reproduce", "--valve", "ideal"], ["error:", "'ideal'", "physical"]),
        (["benchmark", "--agent", "/nonexistent"], ["pma-gym benchmark: error:", "/nonexistent"]),
        (["benchmark", "--baselines", "pid", "--scenarios", "nonsense", "--no-plots"],
         ["pma-gym benchmark: error:", "'nonsense'", "thesis-6"]),
        (["benchmark", "--seeds", "x"], ["error:", "'x'"]),
        (["train", "--algo", "ppo", "--out", "unused", "--timesteps", "-5"], ["pma-gym train: error:", "-5"]),
        (["train", "--algo", "ppo", "--out", "unused", "--n-envs", "0"],
         ["pma-gym train: error:", "--n-envs"]),
        (["train", "--algo", "ppo", "--out", "unused", "--hp", "nonsense_key=3"],
         ["pma-gym train: error:", "nonsense_key", "learning_rate"]),
        (["train", "--algo", "ppo", "--out", "unused", "--hp", "noequals"],
         ["pma-gym train: error:", "noequals"]),
        (["train", "--algo", "ppo", "--out", "unused", "--control-period", "-1"],
         ["pma-gym train: error:", "-1"]),
        (["train", "--algo", "dqn", "--out", "unused"], ["error:", "'dqn'", "ppo"]),
        (["nonsense"], ["error:", "'nonsense'", "reproduce"]),
        (["reproduce", "--dpi", "3000", "--only", "6"], ["pma-gym reproduce: error:", "3000", "[50, 600]"]),
        (["benchmark", "--quick", "--plot-scenario", "bogus", "--no-plots"],
         ["pma-gym benchmark: error:", "'bogus'", "thesis-6", "mismatch-mass-heavy"]),
        (["benchmark", "--baselines"], ["error:", "--baselines", "expected at least one argument"]),
        (["train", "--algo", "ppo", "--out", "unused", "--max-minutes", "-1"],
         ["pma-gym train: error:", "--max-minutes = -1", "> 0"]),
        (["train", "--algo", "ppo", "--out", "unused", "--hp", "n_steps=abc"],
         ["pma-gym train: error:", "n_steps='abc'", "an integer"]),
        (["train", "--algo", "sac", "--out", "unused", "--hp", "learning_starts=1.5"],
         ["pma-gym train: error:", "learning_starts=1.5", "an integer"]),
        # the sb3-contrib algorithms are type-checked against their own defaults too
        (["train", "--algo", "crossq", "--out", "unused", "--hp", "gradient_steps=abc"],
         ["pma-gym train: error:", "gradient_steps='abc'", "an integer"]),
        (["train", "--algo", "tqc", "--out", "unused", "--hp", "top_quantiles_to_drop_per_net=x"],
         ["pma-gym train: error:", "top_quantiles_to_drop_per_net='x'", "an integer"]),
        (["train", "--algo", "recurrentppo", "--out", "unused", "--hp", "n_epochs=2.5"],
         ["pma-gym train: error:", "n_epochs=2.5", "an integer"]),
        # --out that cannot be a folder: a file, a path under a file, a folder of other files
        (["reproduce", "--only", "6", "--out", "AFILE"], ["pma-gym reproduce: error:", "AFILE", "is a file"]),
        (["benchmark", "--quick", "--baselines", "pid", "--no-plots", "--out", "AFILE/sub"],
         ["pma-gym benchmark: error:", "AFILE", "is a file, not a folder"]),
        (["train", "--algo", "ppo", "--timesteps", "64", "--out", "AFILE"],
         ["pma-gym train: error:", "AFILE", "is a file"]),
        (["benchmark", "--quick", "--baselines", "pid", "--no-plots", "--out", "FOLDER"],
         ["pma-gym benchmark: error:", "FOLDER", "other files (no benchmark.md)"]),
        (["antagonist", "--valve", "ideal"], ["error:", "'ideal'", "physical"]),
        (["antagonist", "--runs", "some"], ["error:", "'some'", "required"]),
        (["antagonist", "--dpi", "3000"], ["pma-gym antagonist: error:", "3000", "[50, 600]"]),
        (["antagonist", "--out", "AFILE"], ["pma-gym antagonist: error:", "AFILE", "is a file"]),
        (["antagonist", "--out", "FOLDER"],
         ["pma-gym antagonist: error:", "FOLDER", "other files (no report.md)"]),
    ],
    ids=lambda v: " ".join(v) if isinstance(v, list) and all(isinstance(a, str) for a in v) else None,
)
def test_bad_arguments_give_one_readable_line(args, fragments, tmp_path):
    if args[0] == "train" and args[2] != "dqn" and importlib.util.find_spec("stable_baselines3") is None:
        pytest.skip("without the train extra, train says that first (test_train_without_the_extra)")
    (tmp_path / "AFILE").write_text("not a folder")
    (tmp_path / "FOLDER").mkdir()
    (tmp_path / "FOLDER" / "thesis.tex").write_text("someone's work")
    args = [str(tmp_path / "out") if a == "unused" else a for a in args]
    def place(a: str) -> str:
        return a.replace("AFILE", str(tmp_path / "AFILE")).replace("FOLDER", str(tmp_path / "FOLDER"))

    args, fragments = [place(a) for a in args], [place(f) for f in fragments]
    res = pma_gym(*args)
    assert res.returncode != 0
    assert "Traceback" not in res.stderr
    last = res.stderr.strip().splitlines()[-1]  # argparse prints its usage above the error line
    assert last.startswith("pma-gym") and "error:" in last
    for f in fragments:
        assert f in last, f"{f!r} not in {last!r}"


@pytest.mark.parametrize(
    "config, fragment",
    [("algo: ppo\n", "lacks ['env_id', 'hyperparams']"),
     ("algo: ppo\nenv_id: pma_gym/PMAJoint-v0\nhyperparams: {}\n", "no best_model.zip or model.zip")],
)
def test_incomplete_agent_folder_fails_at_once(config, fragment, tmp_path):
    (tmp_path / "config.yml").write_text(config)
    res = pma_gym("benchmark", "--agent", str(tmp_path), "--quick")
    assert res.returncode != 0 and "Traceback" not in res.stderr
    assert fragment in res.stderr.strip().splitlines()[-1]


@pytest.mark.parametrize("command", [["train", "--algo", "ppo"],
                                     ["benchmark", "--agent", "results/rl-benchmark/joint-ppo"]])
def test_agents_without_the_train_extra_say_what_to_install(command, tmp_path):
    """``pma-gym train`` / ``benchmark --agent`` where SB3 cannot be imported (hidden through
    ``sys.modules``): one line, before any run."""
    argv = [*command, "--out", str(tmp_path / "out")]
    code = ("import sys; sys.modules['stable_baselines3'] = None; from pma_gym.apps.cli import main; "
            f"sys.exit(main({argv!r}))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    last = res.stderr.strip().splitlines()[-1]
    assert last.startswith(f"pma-gym {command[0]}: error:")
    assert "stable_baselines3" in last and "[train]" in last
    assert ("training needs" in last) == (command[0] == "train")  # the benchmark says what it needs
    assert not (tmp_path / "out").exists()


def test_unwritable_out_gives_one_line(tmp_path):
    if os.geteuid() == 0:  # root ignores a chmod; sysfs refuses new entries to root too
        out = "/sys/pma_gym_test_out"
    else:
        (tmp_path / "ro").mkdir(mode=0o555)
        out = str(tmp_path / "ro" / "out")
    res = pma_gym("reproduce", "--only", "6", "--out", out)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0
    assert res.stderr.startswith("pma-gym reproduce: error: cannot write the output folder")
    assert out in res.stderr


def test_defaults_write_under_the_ignored_out_folder():
    from pma_gym.apps.cli import build_parser

    parser = build_parser()
    outs = [parser.parse_args([c]).out for c in ("reproduce", "benchmark", "antagonist")]
    script = open(os.path.join(ROOT, "scripts", "train_all.sh")).read()
    outs.append(script.split("OUT=${OUT:-", 1)[1].split("}", 1)[0])
    for out in outs:
        probe = os.path.join(out, "report.md")
        ignored = subprocess.run(["git", "check-ignore", "-q", probe], cwd=ROOT).returncode == 0
        assert ignored, f"default output {out!r} is not ignored by git"


def test_repeated_agent_flags_all_count():
    from pma_gym.apps.cli import build_parser

    args = build_parser().parse_args(["benchmark", "--agent", "A", "--agent", "B", "C"])
    assert args.agent == ["A", "B", "C"]


def test_benchmark_help_states_the_trust_boundary():
    res = pma_gym("benchmark", "--help")
    text = " ".join(res.stdout.split())
    assert res.returncode == 0
    assert "Load only folders you made or trust" in text and "--trust-pickle" in text
