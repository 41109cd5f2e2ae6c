"""pma_gym.plants: the one table of plant kinds agrees with what it describes."""

from __future__ import annotations

import ast
from pathlib import Path

import gymnasium as gym
import pytest

import pma_gym  # noqa: F401  (registers the ids)
from pma_gym.model.load import LOADS
from pma_gym.plants import (
    ENV_IDS,
    PLANTS,
    AntagonistKind,
    PlantKind,
    plant_kind,
    plant_of_env_id,
    require,
    supporting,
)

ONE_MUSCLE = [kind for kind in PLANTS.values() if isinstance(kind, PlantKind)]


def test_every_one_muscle_kind_names_a_registered_env_of_that_kind_and_a_known_load():
    assert sorted(PLANTS) == ["antagonist", "joint", "length"]
    assert [k.name for k in ONE_MUSCLE] == ["length", "joint"]
    for kind in ONE_MUSCLE:
        assert kind.load in LOADS
        env = gym.make(kind.env_id)
        assert env.unwrapped.plant_kind == kind.name
        env.close()
    assert PLANTS["length"].load == "vertical" and PLANTS["joint"].load == "joint"
    assert isinstance(PLANTS["antagonist"], AntagonistKind)


@pytest.mark.parametrize("name", ["length", "joint", "antagonist"])
def test_each_kind_describes_the_layout_of_its_envs(name):
    # one muscle: state (p, z, zdot), one valve; the pair: (theta, omega, p1, p2), two valves
    kind = PLANTS[name]
    sizes = {"length": (3, 1, 9), "joint": (3, 1, 9), "antagonist": (4, 2, 12)}[name]
    assert (kind.state_size, kind.action_size, len(kind.obs_names)) == sizes
    env = gym.make(kind.env_id)
    assert type(env.unwrapped) is kind.env_class()
    assert env.action_space.shape == (kind.action_size,)
    assert env.observation_space.shape == (len(kind.obs_names),)
    env.close()
    venv = kind.vector_class()(num_envs=2)
    assert venv.action_space.shape == (2, kind.action_size)
    venv.close()
    assert gym.spec(kind.env_id).vector_entry_point == kind.vector_entry_point


@pytest.mark.parametrize("name", ["length", "joint", "antagonist"])
def test_each_kind_names_scenarios_its_env_runs(name):
    kind = PLANTS[name]
    names = sorted(kind.scenarios())
    assert names, name
    env = gym.make(kind.env_id, scenario=names[-1])  # a thesis one for one muscle
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def test_a_capability_lists_its_kinds_and_refuses_the_others_by_name():
    assert supporting("one_muscle") == supporting("identifiable") == ("length", "joint")
    assert supporting("residual_agents") == ("length", "joint")
    assert require("joint", "identifiable", "identification") is PLANTS["joint"]
    with pytest.raises(ValueError, match=r"'antagonist' is not supported by identification; "
                                         r"supported plants are \['length', 'joint'\]"):
        require("antagonist", "identifiable", "identification")
    with pytest.raises(ValueError, match="valid plants are"):
        require("arm", "identifiable", "identification")


def test_settling_bands_and_units_are_the_thesis_scale():
    # docs/model.md 3: stick-slip hunting of 1e-4 m (length) or 1e-2 rad (joint) even with no disturbance
    assert (PLANTS["length"].settling_band, PLANTS["length"].output_unit) == (1e-4, "m")
    assert (PLANTS["joint"].settling_band, PLANTS["joint"].output_unit) == (1e-2, "rad")


def test_env_ids_map_back_to_their_kind():
    for name, kind in PLANTS.items():
        assert ENV_IDS[kind.env_id] == name and plant_of_env_id(kind.env_id) is kind
        assert plant_kind(name) is kind


@pytest.mark.parametrize("bad", ["arm", "Length", None, 3])
def test_an_unknown_kind_is_refused_with_the_valid_ones(bad):
    with pytest.raises(ValueError, match=r"plant = .*valid plants are \['antagonist', 'joint', 'length'\]"):
        plant_kind(bad)


def test_an_unknown_env_id_is_refused_with_the_valid_ones():
    valid = r"'pma_gym/PMAAntagonist-v0', 'pma_gym/PMAJoint-v0', 'pma_gym/PMALength-v0'"
    with pytest.raises(ValueError, match=r"'pma_gym/PMAArm-v0'.*" + valid):
        plant_of_env_id("pma_gym/PMAArm-v0")


# ---------------------------------------------------------------- no kind by name outside the table
ROOT = Path(__file__).resolve().parents[1]
KIND_NAMES = set(PLANTS) | {kind.load for kind in ONE_MUSCLE}


def name_comparisons(source: str) -> list[int]:
    """The lines of ``source`` that compare something with a plant kind's (or its load's) name:
    ``x == "joint"``, ``"length" != x``, ``x in ("length", "joint")``."""
    def names(node: ast.AST) -> bool:
        if isinstance(node, ast.Constant):
            return node.value in KIND_NAMES
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            return any(names(e) for e in node.elts)
        return False

    return [node.lineno for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.Compare) and any(names(n) for n in (node.left, *node.comparators))]


def test_the_finder_sees_each_form_of_comparison():
    src = ('a = x == "joint"\nb = "length" != y\nc = z in ("length", "joint")\nd = w == "vertical"\n'
           'e = v == "z"\n')
    assert name_comparisons(src) == [1, 2, 3, 4]


def test_no_plant_kind_name_is_compared_outside_the_table_of_kinds():
    found = []
    for pkg in ("pma_gym", "baselines", "train"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            if path == ROOT / "pma_gym" / "plants.py":
                continue
            found += [f"{path.relative_to(ROOT)}:{line}" for line in name_comparisons(path.read_text())]
    assert found == [], "ask the PlantKind (pma_gym.plants) instead: " + ", ".join(found)
