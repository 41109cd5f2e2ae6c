"""The thesis catalogue against SPEC section 3, and the random scenario sampler."""

import numpy as np
import pytest

from pma_gym.params import ATM
from pma_gym.scenarios import SCENARIOS, THESIS_SCENARIOS, RandomScenario, get_scenario

NAMES = ["thesis-1-0.5kg", "thesis-1-1.0kg", "thesis-1-1.5kg"] + [f"thesis-{i}" for i in range(2, 16)]


def test_all_fifteen_experiments_by_name():
    assert list(THESIS_SCENARIOS) == NAMES
    for name in NAMES:
        s = SCENARIOS[name]
        assert s.duration == 9.0 and s.z_init == 0.065
        assert s.step_times() in ([], [3.0, 6.0])


@pytest.mark.parametrize(
    "name, plant, friction, param, values",
    [("thesis-2", "length", "karnopp", "ms", (1.5, 1.0, 1.5)),
     ("thesis-4", "length", "viscous", "ms", (1.5, 1.0, 1.5)),
     ("thesis-6", "joint", "karnopp", "ms", (0.75, 0.5, 0.75)),
     ("thesis-8", "joint", "karnopp", "ps", (303975, 202488, 303975)),
     ("thesis-9", "joint", "karnopp", "ps", (303975, 506625, 303975)),
     ("thesis-10", "joint", "karnopp", "ps", (303975, 506625, 303975)),
     ("thesis-11", "joint", "karnopp", "T", (298, 318, 298))],
)
def test_table_5_2(name, plant, friction, param, values):
    s = SCENARIOS[name]
    assert (s.plant, s.friction) == (plant, friction)
    p0 = s.initial_params()
    seq = [getattr(p0, param)] + [st.changes[param] for st in s.schedule]
    np.testing.assert_allclose(seq, values)


def test_set_points_and_sinusoids():
    assert SCENARIOS["thesis-2"].reference(1.0)[0] == 0.060
    assert SCENARIOS["thesis-6"].reference(1.0)[0] == 0.9
    for n in (8, 9, 11):
        assert SCENARIOS[f"thesis-{n}"].reference(1.0)[0] == 1.2
    assert SCENARIOS["thesis-3"].reference(0.5)[0] == pytest.approx(0.064)
    assert SCENARIOS["thesis-7"].reference(0.5)[0] == pytest.approx(1.3)
    assert SCENARIOS["thesis-13"].initial_params().zdot_thr == 0.02
    assert SCENARIOS["thesis-14"].initial_params().F_thr == 0.15
    assert SCENARIOS["thesis-15"].initial_params().F_thr == 1.0
    assert SCENARIOS["thesis-12"].reference == SCENARIOS["thesis-7"].reference


@pytest.mark.parametrize("plant", ["length", "joint"])
def test_random_scenarios_in_range(plant):
    sampler = get_scenario("random", plant)
    rng = np.random.default_rng(0)
    for _ in range(50):
        s = sampler.sample(rng)
        p = s.initial_params()
        assert s.plant == plant
        assert 0.5 <= p.ms <= (1.5 if plant == "length" else 1.0)
        for step in s.schedule:
            assert 0 < step.t < s.duration
            if "ps" in step.changes:
                assert 2.5 * ATM <= step.changes["ps"] <= 5 * ATM


def test_scenario_plant_mismatch_and_unknown_names():
    with pytest.raises(ValueError, match="joint"):
        get_scenario("thesis-6", "length")
    with pytest.raises(ValueError, match="valid names"):
        get_scenario("thesis-16", "joint")
    with pytest.raises(ValueError, match="plant"):
        RandomScenario(plant="arm")
