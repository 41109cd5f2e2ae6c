"""The thesis catalogue against docs/model.md section 3, and the random and training scenario samplers."""

import numpy as np
import pytest

from pma_gym.params import ATM
from pma_gym.scenarios import (
    SCENARIOS,
    THESIS_SCENARIOS,
    FixedScenarioSet,
    HoldableRandomScenario,
    RandomScenario,
    eval_scenarios,
    get_scenario,
    holding_pressure,
)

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


# ---------------------------------------------------------------- training samplers
def test_training_scenarios_can_hold_their_reference_and_are_not_thesis():
    s = HoldableRandomScenario(plant="joint", ps=(2 * ATM, 5 * ATM), margin=1.15)
    rng = np.random.default_rng(0)
    for _ in range(30):
        sc = s.sample(rng)
        assert sc.name == "random"
        lo, hi = sc.reference.bounds()
        masses = [sc.params["ms"]] + [st.changes["ms"] for st in sc.schedule if "ms" in st.changes]
        need = holding_pressure("joint", np.linspace(lo, hi, 9), max(masses))
        assert sc.params["ps"] >= 1.15 * need * (1 - 1e-12)
        for st in sc.schedule:
            if "ps" in st.changes:
                assert st.changes["ps"] >= 1.15 * need * (1 - 1e-12)


def test_training_scenario_sine_ranges_reach_the_reference():
    # a pinned amplitude of 0.4 of the 0.5 rad range: every drawn reference swings 0.4 rad peak to peak
    s = RandomScenario(plant="joint", sine_amplitude=(0.4, 0.4), sine_frequency=(0.5, 0.5), max_steps=0)
    t = np.linspace(0.0, 9.0, 9001)
    for sc in (s.sample(np.random.default_rng(k)) for k in range(5)):
        y = sc.reference(t)[0]
        assert y.max() - y.min() > 0.4 - 1e-3
    with pytest.raises(ValueError, match=r"RandomScenario: sine_amplitude = \(0.0, 0.7\).*\[0, 0.5\]"):
        RandomScenario(plant="joint", sine_amplitude=(0.0, 0.7))


def test_holding_pressure_matches_equation_4_48_by_hand():
    # joint at alpha = 0.9 rad, ms = 0.75 kg, by hand: z = 0.1*(cos 0.45 - 1) + 0.079 = 0.069043 m,
    # Fext = 0.75*9.81*cos 0.9/sin 0.45 = 10.513 N, dV/dz = a8 - a10*z^2 = 6.2933e-5 m^2,
    # p = (Fext - K*z)/(dV/dz) + p0 = (10.513 - 2.7617)/6.2933e-5 + 101325 = 2.2449e5 Pa
    assert holding_pressure("joint", [0.9], 0.75) == pytest.approx(2.2449e5, rel=2e-3)


def test_fixed_scenario_set_cycles_and_eval_set_is_reproducible():
    s = HoldableRandomScenario(plant="joint")
    a, b = eval_scenarios(s, 3, 7), eval_scenarios(s, 3, 7)
    assert [x.params for x in a] == [x.params for x in b] and a[0].params != a[1].params
    fs = FixedScenarioSet(a)
    rng = np.random.default_rng(0)
    assert [fs.sample(rng).name for _ in range(4)] == ["eval-0", "eval-1", "eval-2", "eval-0"]
