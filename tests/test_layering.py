"""The layers run one way (applications -> train -> baselines -> core -> model).

With ``baselines``, ``train`` and ``pma_gym.apps`` blocked, the core modules import and an env runs
an episode step (in a fresh interpreter, so that modules other tests imported already do not hide
an import); and the import graph of the sources, lazy imports included, has no circle and no
import from a lower layer into a higher one.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ("pma_gym", "pma_gym.params", "pma_gym.plants", "pma_gym.model", "pma_gym.references",
        "pma_gym.scenarios", "pma_gym.envs", "pma_gym.envs.vector", "pma_gym.metrics", "pma_gym.rollout",
        "pma_gym.validation", "pma_gym.render", "pma_gym.evaluation", "pma_gym.output", "pma_gym.paramfile")
APPLICATIONS = ("baselines", "train", "pma_gym.apps")


def run_blocked(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a new interpreter where importing any application raises ImportError."""
    block = "import sys\n" + "".join(f"sys.modules[{name!r}] = None\n" for name in APPLICATIONS)
    return subprocess.run([sys.executable, "-c", block + textwrap.dedent(code)], capture_output=True,
                          text=True, cwd=ROOT, timeout=600)


def test_core_modules_import_without_the_applications():
    res = run_blocked(f"""
        import importlib, traceback
        for name in {CORE!r}:
            try:
                importlib.import_module(name)
            except ImportError:
                print(name, "imports an application:", traceback.format_exc().splitlines()[-1])
    """)
    assert res.returncode == 0 and res.stdout == "", res.stdout + res.stderr


def test_the_applications_are_blocked_there():
    for name in APPLICATIONS:
        res = run_blocked(f"import {name}")
        assert res.returncode != 0 and "halted; None in sys.modules" in res.stderr, name


def test_core_envs_run_without_the_applications():
    res = run_blocked("""
        import gymnasium as gym
        import numpy as np
        import pma_gym
        from pma_gym.envs.vector import PMAVectorEnv
        from pma_gym.scenarios import HELD_OUT, make_sampler

        for env_id in ("pma_gym/PMALength-v0", "pma_gym/PMAJoint-v0"):
            env = gym.make(env_id)
            env.reset(seed=0)
            obs, r, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
            assert np.all(np.isfinite(obs))
        venv = PMAVectorEnv(num_envs=3, plant="joint", scenario=make_sampler("joint"))
        venv.reset(seed=0)
        venv.step(np.zeros((3, 1)))
        HELD_OUT["sticky-steps"].sample(np.random.default_rng(0))
        print("ok")
    """)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr


# ---------------------------------------------------------------- the import graph
PACKAGES = ("pma_gym", "baselines", "train")
#: the layers, lowest first: a module imports only from its own layer or below
LAYERS = ("model", "core", "baselines", "train", "applications")


def module_files() -> dict[str, tuple[Path, bool]]:
    """Every module of the packages: dotted name -> (file, is a package's ``__init__``)."""
    out = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            is_pkg = parts[-1] == "__init__"
            out[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of the packages it imports anywhere in its source, lazy imports inside
    functions included (``from a import b`` counts as ``a.b`` where that is a module, else ``a``)."""
    mods = module_files()
    graph = {}
    for name, (path, is_pkg) in mods.items():
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                src = node.module or ""
                if node.level:  # relative: from the module's own package upward
                    base = name.split(".") if is_pkg else name.split(".")[:-1]
                    src = ".".join(base[:len(base) - node.level + 1] + ([src] if src else []))
                targets.update(f"{src}.{a.name}" if f"{src}.{a.name}" in mods else src for a in node.names)
        graph[name] = {t for t in targets if t in mods and t != name}
    return graph


def layer(module: str) -> int:
    """The index in ``LAYERS`` of a module: ``pma_gym.apps`` and the ``python -m pma_gym`` entry
    are applications; the model with its parameters and plant table is the bottom."""
    top = module.split(".")[0]
    if module.startswith("pma_gym.apps") or module == "pma_gym.__main__":
        return LAYERS.index("applications")
    if top in ("train", "baselines"):
        return LAYERS.index(top)
    if module.startswith("pma_gym.model") or module in ("pma_gym.params", "pma_gym.validation",
                                                          "pma_gym.plants"):
        return LAYERS.index("model")
    return LAYERS.index("core")


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_graph_sees_lazy_and_relative_imports():
    graph = import_graph()
    assert "pma_gym.envs.backend" in graph["pma_gym.envs.base"]  # a top-level import
    assert "train.agent" in graph["pma_gym.apps.benchmark"]  # one inside a method
    assert len(graph) > 60


def test_no_import_circles():
    assert cycles(import_graph()) == []


def test_cycle_finder_finds_a_planted_circle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_layer_imports_a_higher_one():
    up = [f"{m} ({LAYERS[layer(m)]}) imports {t} ({LAYERS[layer(t)]})"
          for m, targets in import_graph().items() for t in sorted(targets) if layer(t) > layer(m)]
    assert up == []
