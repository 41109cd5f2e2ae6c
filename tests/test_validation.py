"""Bad input: every public constructor and command answers with a ValueError that names the
argument, the value given and what is allowed. One test per case."""

from __future__ import annotations

import math
import re

import gymnasium as gym
import numpy as np
import pytest

import pma_gym  # noqa: F401  (registers the envs)
from baselines import PID, FlatnessController
from pma_gym.envs import PMAJointEnv, PMALengthEnv
from pma_gym.envs.vector import PMAVectorEnv
from pma_gym.model.plant import Plant
from pma_gym.params import PMAParams
from pma_gym.references import Constant, Sinusoid, SmoothStep, random_smooth
from pma_gym.scenarios import ParamStep, RandomScenario, Scenario, get_scenario
from pma_gym.validation import steps_per_period

ENVS = [PMALengthEnv, PMAJointEnv]


def raises(*fragments: str):
    """pytest.raises(ValueError) whose message contains every fragment (literally)."""
    return pytest.raises(ValueError, match="(?s)" + "".join(f"(?=.*{re.escape(f)})" for f in fragments))


# ---------------------------------------------------------------- PMAParams
@pytest.mark.parametrize(
    "name, value, allowed",
    [
        ("ms", 0.0, "(0, inf)"),
        ("ms", -1.0, "(0, inf)"),
        ("T", 0.0, "(0, inf)"),
        ("T", -5.0, "(0, inf)"),
        ("R", 0.0, "(0, inf)"),
        ("eta", 1.0, "(1, inf)"),
        ("c", -1e-7, "(0, inf)"),
        ("zdot_thr", -1e-4, "[0, inf)"),
        ("F_thr", -0.5, "[0, inf)"),
        ("C", -1.0, "[0, inf)"),
        ("K", -1.0, "[0, inf)"),
        ("ms", math.nan, "(0, inf)"),
        ("ms", math.inf, "(0, inf)"),
        ("ps", [3e5, -1.0], "(0, inf)"),
    ],
)
def test_params_out_of_range(name, value, allowed):
    with raises(f"PMAParams.{name}", repr(value), allowed):
        PMAParams(**{name: value})


def test_params_not_a_number():
    with raises("PMAParams.ms", "'heavy'", "not a number", "(0, inf)"):
        PMAParams(ms="heavy")


def test_params_ps_not_above_p0():
    with raises("PMAParams.ps", "101325.0", "above the ambient pressure p0"):
        PMAParams(ps=101325.0)
    with raises("PMAParams.ps", "90000.0", "above the ambient pressure p0"):
        PMAParams(ps=90000.0)


def test_params_link_not_above_relaxation_length():
    with raises("PMAParams.L", "0.079", "above the relaxation length z0"):
        PMAParams(L=0.079)


def test_params_z_min_not_below_z_max():
    with raises("PMAParams.z_min", "0.15", "below z_max"):
        PMAParams(z_min=0.15)


def test_params_z_min_not_below_flatness_pole():
    # h/sqrt(3) = 0.0289 m < z_min = 0.052 m: no working range is left
    with raises("PMAParams.z_min", "0.052", "min(z_max, h/sqrt(3))"):
        PMAParams(h=0.05)


def test_params_with_changes_unknown_name_lists_valid():
    with raises("unknown parameter(s) ['mass']", "'ms'", "'ps'", "'T'"):
        PMAParams().with_changes(mass=1.0)


def test_params_with_changes_validates_value():
    with raises("PMAParams.ms", "-2"):
        PMAParams().with_changes(ms=-2)


# ---------------------------------------------------------------- Plant components
@pytest.mark.parametrize(
    "kind, value, valid",
    [
        ("load", "horizontal", ["'joint'", "'vertical'"]),
        ("valve", "ideal", ["'physical'", "'thesis'"]),
        ("friction", "coulomb", ["'karnopp'", "'viscous'"]),
        ("integrator", "rk45", ["'euler'", "'rk4'"]),
    ],
)
def test_plant_unknown_component(kind, value, valid):
    with raises(f"unknown {kind}", repr(value), "valid names", *valid):
        Plant(**{kind: value})


def test_plant_component_not_a_name():
    with raises("unknown valve", "3", "valid names"):
        Plant(valve=3)


# ---------------------------------------------------------------- references
def test_constant_not_finite():
    with raises("Constant.value", "nan", "finite"):
        Constant(math.nan)


@pytest.mark.parametrize("name", ["offset", "amplitude", "omega", "phase"])
def test_sinusoid_not_finite(name):
    kwargs = {"offset": 0.06, "amplitude": 0.004, name: math.inf}
    with raises(f"Sinusoid.{name}", "inf", "finite"):
        Sinusoid(**kwargs)


def test_sinusoid_not_a_number():
    with raises("Sinusoid.amplitude", "'big'", "finite number"):
        Sinusoid(0.06, "big")


@pytest.mark.parametrize("duration", [0.0, -0.5])
def test_smooth_step_duration_not_positive(duration):
    with raises("SmoothStep.duration", repr(duration), "positive"):
        SmoothStep(0.06, 0.07, duration=duration)


def test_smooth_step_not_finite():
    with raises("SmoothStep.end", "nan", "finite"):
        SmoothStep(0.06, math.nan)


def test_random_smooth_low_not_below_high():
    with raises("low < high", "low=0.07", "high=0.06"):
        random_smooth(np.random.default_rng(0), 0.07, 0.06, 9.0)


def test_random_smooth_duration_not_positive():
    with raises("random_smooth.duration", "0.0", "positive"):
        random_smooth(np.random.default_rng(0), 0.06, 0.07, 0.0)


def test_random_smooth_negative_changes():
    with raises("random_smooth.n_changes", "-1", "integer >= 0"):
        random_smooth(np.random.default_rng(0), 0.06, 0.07, 9.0, n_changes=-1)


# ---------------------------------------------------------------- ParamStep / Scenario
def test_param_step_negative_time():
    with raises("ParamStep.t", "-1.0", ">= 0"):
        ParamStep(-1.0, {"ms": 1.0})


def test_param_step_unknown_parameter_lists_schedulable():
    with raises("unknown parameter(s) ['mass']", "'ms'", "'ps'", "'T'", "'F_thr'"):
        ParamStep(3.0, {"mass": 1.0})


def test_param_step_value_not_finite():
    with raises("ParamStep.changes['ms']", "nan", "finite"):
        ParamStep(3.0, {"ms": math.nan})


def test_param_step_changes_not_a_mapping():
    with raises("ParamStep.changes", "mapping"):
        ParamStep(3.0, [("ms", 1.0)])


def _scenario(**kw):
    base = dict(name="s", plant="length", reference=Constant(0.06))
    base.update(kw)
    return Scenario(**base)


def test_scenario_times_out_of_order():
    sched = (ParamStep(6.0, {"ms": 1.0}), ParamStep(3.0, {"ms": 1.5}))
    with raises("schedule times", "[6.0, 3.0]", "strictly increasing"):
        _scenario(schedule=sched)


def test_scenario_repeated_time():
    sched = (ParamStep(3.0, {"ms": 1.0}), ParamStep(3.0, {"ms": 1.5}))
    with raises("schedule times", "[3.0, 3.0]", "strictly increasing"):
        _scenario(schedule=sched)


def test_scenario_step_after_duration():
    with raises("schedule time", "12.0", "duration", "9.0"):
        _scenario(schedule=(ParamStep(12.0, {"ms": 1.0}),))


def test_scenario_schedule_reaches_invalid_value():
    with raises("schedule step at t = 3.0", "PMAParams.ms", "-1.0", "(0, inf)"):
        _scenario(schedule=(ParamStep(3.0, {"ms": -1.0}),))


def test_scenario_schedule_ps_below_ambient():
    with raises("schedule step at t = 3.0", "PMAParams.ps", "above the ambient pressure"):
        _scenario(schedule=(ParamStep(3.0, {"ps": 9e4}),))


def test_scenario_unknown_parameter_lists_valid():
    with raises("Scenario.params", "['mass']", "'ms'", "'z_max'"):
        _scenario(params={"mass": 1.0})


def test_scenario_invalid_parameter_value():
    with raises("Scenario 's'", "PMAParams.T", "-3"):
        _scenario(params={"T": -3})


def test_scenario_unknown_plant():
    with raises("Scenario.plant", "'arm'", "'length'", "'joint'"):
        _scenario(plant="arm")


def test_scenario_unknown_friction():
    with raises("Scenario.friction", "'dry'", "'karnopp'", "'viscous'"):
        _scenario(friction="dry")


@pytest.mark.parametrize("duration", [0.0, -9.0, math.nan])
def test_scenario_duration_not_positive(duration):
    with raises("Scenario.duration", repr(duration), "positive"):
        _scenario(duration=duration)


def test_scenario_reference_not_a_reference():
    with raises("Scenario.reference", "0.06", "Reference"):
        _scenario(reference=0.06)


def test_scenario_schedule_entry_not_a_step():
    with raises("Scenario.schedule", "ParamStep"):
        _scenario(schedule=((3.0, {"ms": 1.0}),))


@pytest.mark.parametrize("z", [0.05, 0.052, 0.09, math.nan])
def test_scenario_length_initial_state_outside_working_range(z):
    # working range (z_min, min(z_max, h/sqrt(3))) = (0.052, 0.08776) m, docs/model.md 1.2
    with raises("Scenario.z_init", repr(z), "outside the working range", "0.052", "0.0877"):
        _scenario(z_init=z)


def test_scenario_joint_initial_state_at_straight_joint():
    # the joint needs z in [z_min, z0) (docs/model.md 1.3)
    with raises("Scenario.z_init", "0.08", "outside the working range", "0.079"):
        _scenario(plant="joint", reference=Constant(0.9), z_init=0.08)


def test_scenario_initial_state_needs_negative_pressure():
    # K = 1000 N/m: (ms*g - K*z)/dVdz + p0 = (9.81 - 65)/7.45e-5 + 101325 < 0 Pa (eq. 4.48)
    with raises("Scenario.z_init", "0.065", "equilibrium pressure", "not a positive pressure"):
        _scenario(params={"K": 1000.0})


@pytest.mark.parametrize(
    "plant, reference, fragments",
    [
        # a length in millimetres instead of metres
        ("length", Constant(60.0), ["reference spans [60, 60] m", "(0.052, 0.0877572) m"]),
        ("length", Sinusoid(0.06, 0.03), ["reference spans [0.03, 0.09] m", "working range"]),
        # an angle in degrees instead of radians; alpha(z_min) = 1.505 rad (docs/model.md 1.3)
        ("joint", Constant(60.0), ["reference spans [60, 60] rad", "(0, 1.505) rad"]),
        ("joint", Sinusoid(1.1, 0.5), ["reference spans [0.6, 1.6] rad", "(0, 1.505) rad"]),
        ("joint", Constant(-0.2), ["reference spans [-0.2, -0.2] rad", "(0, 1.505) rad"]),
    ],
)
def test_scenario_reference_outside_working_range(plant, reference, fragments):
    with raises("Scenario 's'", *fragments):
        _scenario(plant=plant, reference=reference)


def test_scenario_reference_not_finite():
    class Broken(Constant):
        def __call__(self, t):
            y, *rest = super().__call__(t)
            return (np.where(np.asarray(t) > 4.0, np.nan, y), *rest)

    with raises("Scenario 's'", "reference not finite", "9.0"):
        _scenario(reference=Broken(0.06))


# ---------------------------------------------------------------- RandomScenario / get_scenario
@pytest.mark.parametrize(
    "kwargs, fragments",
    [
        ({"plant": "arm"}, ["RandomScenario.plant", "'arm'", "'joint'"]),
        ({"mass": (1.0, 0.5)}, ["RandomScenario.mass", "(1.0, 0.5)", "low <= high"]),
        ({"mass": (-1.0, 1.0)}, ["RandomScenario.mass", "PMAParams.ms", "-1.0"]),
        ({"mass": (0.5,)}, ["RandomScenario.mass", "(low, high) pair"]),
        ({"ps": (5e4, 3e5)}, ["RandomScenario.ps", "above the ambient pressure"]),
        ({"T": (-10.0, 300.0)}, ["RandomScenario.T", "PMAParams.T"]),
        ({"zdot_thr": (0.0, 1e-3)}, ["RandomScenario.zdot_thr", "positive"]),
        ({"F_thr": (-1.0, 1.0)}, ["RandomScenario.F_thr", "PMAParams.F_thr"]),
        ({"max_steps": -1}, ["RandomScenario.max_steps", "-1", "integer >= 0"]),
        ({"duration": 0.0}, ["RandomScenario.duration", "0.0", "positive"]),
        ({"reference_range": (0.8, 1.6)}, ["RandomScenario.reference_range", "1.6", "working range"]),
        ({"reference_range": (-0.2, 1.0)}, ["RandomScenario.reference_range", "positive"]),
        ({"plant": "length", "reference_range": (0.05, 0.07)},
         ["RandomScenario.reference_range", "0.05", "working range"]),
    ],
)
def test_random_scenario_bad_ranges(kwargs, fragments):
    with raises(*fragments):
        RandomScenario(**kwargs)


def test_get_scenario_unknown_name_lists_valid():
    with raises("unknown scenario", "'thesis-99'", "'thesis-2'", "'random'"):
        get_scenario("thesis-99", "length")


def test_get_scenario_wrong_plant():
    with raises("'thesis-2'", "'length'", "'joint'"):
        get_scenario("thesis-2", "joint")


def test_get_scenario_not_a_scenario():
    with raises("scenario must be", "42"):
        get_scenario(42, "length")


# ---------------------------------------------------------------- env keyword arguments
@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("value", [0.0, -1e-3, math.nan, math.inf, "1ms", True])
def test_env_dt(env_cls, value):
    with raises("dt", repr(value), "positive finite number"):
        env_cls(dt=value)


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("value", [0, -2, 1.5, "4"])
def test_env_substeps(env_cls, value):
    with raises("substeps", repr(value), "positive integer"):
        env_cls(substeps=value)


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("value", [0.0, -5.0, math.inf])
def test_env_u_max(env_cls, value):
    with raises("u_max", repr(value), "positive finite number"):
        env_cls(u_max=value)


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize(
    "kwargs, fragments",
    [({"friction": "coulomb"}, ("unknown friction", "'coulomb'", "'karnopp'", "'viscous'")),
     ({"valve": "ideal"}, ("unknown valve", "'ideal'", "'physical'", "'thesis'")),
     ({"integrator": "rk45"}, ("unknown integrator", "'rk45'", "'euler'", "'rk4'")),
     ({"scenario": "nope"}, ("unknown scenario", "'nope'", "'thesis-6'", "'random'")),
     ({"render_mode": "ascii"}, ("render_mode", "'ascii'", "'human'", "'rgb_array'")),
     ({"params": {"ms": -1}}, ("PMAParams.ms", "-1", "(0, inf)"))],
    ids=lambda v: next(iter(v)) if isinstance(v, dict) else None,
)
def test_env_unknown_names_and_bad_values(env_cls, kwargs, fragments):
    with raises(*fragments):
        env_cls(**kwargs)


def test_env_scenario_for_other_plant():
    with raises("'thesis-6'", "'joint'", "'length'"):
        PMALengthEnv(scenario="thesis-6")


@pytest.mark.parametrize("env_cls", ENVS)
def test_env_params_unknown_name(env_cls):
    with raises("unknown parameter(s) ['mass']", "'ms'"):
        env_cls(params={"mass": 1.0})


@pytest.mark.parametrize("env_cls", ENVS)
def test_env_params_wrong_type(env_cls):
    with raises("params must be", "PMAParams", "3"):
        env_cls(params=3)


@pytest.mark.parametrize("env_cls", ENVS)
def test_env_params_must_be_scalars(env_cls):
    with raises("params ['K']", "arrays", "list of scenarios"):
        env_cls(params=PMAParams(K=np.array([40.0, 20.0])))


def test_vector_env_params_must_be_scalars_and_says_how_to_batch_them():
    from pma_gym.envs.vector import PMAVectorEnv

    with raises("params ['K']", "arrays", "list of scenarios"):
        PMAVectorEnv(num_envs=2, params=PMAParams(K=np.array([40.0, 20.0])))


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("name", ["error_weight", "effort_weight", "rate_weight", "abs_error_weight",
                                  "termination_penalty"])
@pytest.mark.parametrize("value", [-1.0, math.nan, "high"])
def test_env_reward_weights(env_cls, name, value):
    with raises(name, repr(value), ">= 0"):
        env_cls(**{name: value})


def test_env_via_gym_make_reports_the_same():
    with raises("unknown valve", "'ideal'", "'physical'"):
        gym.make("pma_gym/PMAJoint-v0", valve="ideal")


def test_env_dt_longer_than_scenario():
    sc = Scenario("short", "length", Constant(0.06), duration=0.01)
    env = PMALengthEnv(scenario=sc, dt=0.1)
    with raises("dt", "0.1", "'short'", "duration"):
        env.reset(seed=0)


def test_env_params_move_scenario_start_out_of_range():
    # scenario thesis-2 starts at z = 0.065 m; with z_min = 0.07 m that is outside the working range
    env = PMALengthEnv(scenario="thesis-2", params={"z_min": 0.07})
    with raises("z_init", "0.065", "outside the working range", "0.07"):
        env.reset(seed=0)


# ---------------------------------------------------------------- reset options
@pytest.mark.parametrize("env_cls", ENVS)
def test_reset_unknown_option(env_cls):
    with raises("unknown reset option(s) ['seed']", "'scenario'", "'state'"):
        env_cls().reset(options={"seed": 3})


@pytest.mark.parametrize("env_cls", ENVS)
def test_reset_options_not_a_dict(env_cls):
    with raises("options", "'thesis-2'", "dict"):
        env_cls().reset(options="thesis-2")


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("state", [(2e5, 0.065), (2e5, 0.065, 0.0, 1.0), "abc", 5.0])
def test_reset_state_wrong_shape(env_cls, state):
    with raises("options['state']", repr(state), "three finite numbers"):
        env_cls().reset(options={"state": state})


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("state", [(math.nan, 0.065, 0.0), (2e5, 0.065, math.inf), (0.0, 0.065, 0.0),
                                   (-1e5, 0.065, 0.0)])
def test_reset_state_not_finite_or_pressure_not_positive(env_cls, state):
    with raises("options['state']", "p > 0"):
        env_cls().reset(options={"state": state})


@pytest.mark.parametrize("env_cls, z, edge", [(PMALengthEnv, 0.09, "0.0877"), (PMALengthEnv, 0.05, "0.052"),
                                              (PMAJointEnv, 0.0795, "0.079"), (PMAJointEnv, 0.051, "0.052")])
def test_reset_state_outside_working_range(env_cls, z, edge):
    with raises("options['state']", repr(z), "outside the working range", edge):
        env_cls().reset(options={"state": (2e5, z, 0.0)})


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("seed", ["abc", -1, 1.5, True])
def test_reset_seed(env_cls, seed):
    with raises("seed", repr(seed), "integer >= 0"):
        env_cls().reset(seed=seed)


def test_reset_option_scenario_for_other_plant():
    with raises("'thesis-2'", "'length'", "'joint'"):
        PMAJointEnv().reset(options={"scenario": "thesis-2"})


def test_failed_reset_leaves_no_episode():
    env = PMALengthEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.reset(options={"state": (2e5, 0.2, 0.0)})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0]))


# ---------------------------------------------------------------- step
@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("action", [np.array([np.nan]), np.array([np.inf]), np.array([-np.inf]),
                                    [float("nan")]])
def test_step_non_finite_action(env_cls, action):
    env = env_cls()
    env.reset(seed=0)
    with raises("action", "finite voltage", "[-5, 5] V"):
        env.step(action)


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("action", [np.array([1.0, 2.0]), np.zeros((0,)), "open"])
def test_step_malformed_action(env_cls, action):
    env = env_cls()
    env.reset(seed=0)
    with raises("action", "one finite voltage"):
        env.step(action)


@pytest.mark.parametrize("env_cls", ENVS)
@pytest.mark.parametrize("action, applied", [(1e3, 5.0), (-7.5, -5.0), (4.0, 4.0)])
def test_step_out_of_range_action_is_clipped(env_cls, action, applied):
    env = env_cls(u_max=5.0)
    env.reset(seed=0)
    obs, _, _, _, info = env.step(np.array([action], dtype=np.float32))
    assert info["u"] == pytest.approx(applied)
    assert obs[-1] == pytest.approx(applied / 5.0)  # last observation entry is U / u_max


@pytest.mark.parametrize("env_cls", ENVS)
def test_step_before_reset(env_cls):
    with pytest.raises(RuntimeError, match="reset"):
        env_cls().step(np.array([0.0]))


@pytest.mark.parametrize("env_cls", ENVS)
def test_step_after_termination(env_cls):
    env = env_cls(friction="viscous")
    env.reset(seed=0)
    for _ in range(20000):
        _, _, terminated, truncated, info = env.step(np.array([5.0]))
        if terminated or truncated:
            break
    assert terminated, "full voltage must drive the muscle out of its working range"
    with pytest.raises(RuntimeError, match=re.escape(info["termination_reason"])):
        env.step(np.array([0.0]))
    env.reset(seed=0)  # a reset starts a fresh episode
    env.step(np.array([0.0]))


# ---------------------------------------------------------------- the batched env answers alike
@pytest.mark.parametrize(
    "kwargs, fragments",
    [
        ({"num_envs": 0}, ["num_envs", "0", "positive integer"]),
        ({"num_envs": 2.5}, ["num_envs", "2.5", "positive integer"]),
        ({"plant": "arm"}, ["plant", "'arm'", "'joint'", "'length'"]),
        ({"valve": "ideal"}, ["unknown valve", "'ideal'", "'physical'"]),
        ({"dt": -1.0}, ["dt", "-1.0", "positive"]),
        ({"num_envs": 2, "scenario": ["thesis-2"]}, ["scenario", "1", "num_envs", "2"]),
        ({"scenario": "nope"}, ["unknown scenario", "'nope'", "'random'"]),
    ],
)
def test_vector_env_bad_arguments(kwargs, fragments):
    with raises(*fragments):
        PMAVectorEnv(**kwargs)


@pytest.mark.parametrize(
    "actions", [np.array([[np.nan], [0.0]]), np.zeros((3, 1)), np.array([[np.inf], [1.0]])]
)
def test_vector_env_bad_actions(actions):
    venv = PMAVectorEnv(num_envs=2)
    venv.reset(seed=0)
    with raises("actions", "finite voltages"):
        venv.step(actions)


@pytest.mark.parametrize(
    "make, match",
    [(lambda: FlatnessController(poles=None), "poles"),
     (lambda: FlatnessController(control_period=-1.0), "control_period"),
     (lambda: PID(u_max=-1.0), "u_max"),
     (lambda: PID(control_period=0.0), "control_period"),
     (lambda: PMAVectorEnv(2, plant=[]), "plant")],
)
def test_controllers_and_vector_env_reject_bad_arguments(make, match):
    with pytest.raises(ValueError, match=match):
        make()


# ---------------------------------------------------------------- control periods
@pytest.mark.parametrize("period, dt, hold", [(0.01, 1e-3, 10), (1e-3, 1e-3, 1), (0.03, 0.01, 3)])
def test_steps_per_period_counts_whole_steps(period, dt, hold):
    assert steps_per_period("control_period", period, dt) == hold


@pytest.mark.parametrize("period", [0.0105, 5e-4, 0.0, -0.01, float("nan"), True, "0.01"])
def test_steps_per_period_refuses_a_period_that_is_no_whole_multiple(period):
    with raises("control_period", repr(period)):
        steps_per_period("control_period", period, 1e-3)


# ---------------------------------------------------------------- the one resolver
def test_resolve_takes_a_name_an_accepted_object_or_refuses_naming_the_valid_names():
    from pma_gym.validation import resolve

    registry = {"b": 2, "a": 1}
    assert resolve("a", registry, int, "x = {value!r}; valid {names}") == 1
    assert resolve(7, registry, int, "x = {value!r}; valid {names}") == 7  # accepted as it is
    assert resolve("b", registry, int, "", make=lambda v: v * 10) == 20
    assert resolve(len, registry, callable, "") is len
    assert resolve("eso", ("eso", "hgo"), int, "") == "eso"  # a collection of names gives the name
    with raises("x = 'c'; valid ['a', 'b']"):
        resolve("c", registry, int, "x = {value!r}; valid {names}")
    with raises("x = 'c'; valid ['b', 'a']"):
        resolve("c", registry, int, "x = {value!r}; valid {names}", names=list(registry))
    with raises("not a name: 2.5"):
        resolve(2.5, registry, int, "x = {value!r}", wrong_type="not a name: {value!r}")
