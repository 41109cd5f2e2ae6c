"""The antagonistic joint's scenario catalogue and its training sampler (docs/model.md 11.8).

The thesis' disturbance families carried over to the pair as named ``Run``s of the model-loop
runner (``pma_gym.antagonist_runs.simulate``): reference steps and sines, link-mass steps,
supply-pressure steps, temperature steps and friction thresholds, plus a co-contraction change at
a held angle and a fast move near the torque limit. Parameter steps happen at 2 s and back at 4 s
of a 6 s run (the thesis' 3 s and 6 s of 9 s, shortened); the controller is not told of them.
Every run keeps both pressures its references need inside [p0, ps] before, during and after
the steps.

``sample_run`` draws a training run (random references, co-contraction and parameter steps) from
a numpy Generator; its ranges are ``SAMPLER_RANGES`` and it never gives a catalogue run.
``TrainingRuns`` is that sampler as an env's ``scenario`` (a new run at each reset);
``FixedRuns`` a fixed evaluation set drawn from it once, run in turn.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from pma_gym.antagonist_runs import BAR, Run, spec_runs
from pma_gym.model import antagonist as ant
from pma_gym.params import ATM, PMAParams
from pma_gym.references import Constant, Reference, Sinusoid, SmoothStep, Sum
from pma_gym.validation import resolve

_JOINT = ant.AntagonistParams()
_TABLE = PMAParams()
SINE = Sinusoid(0.0, 0.5, math.pi, -math.pi / 2)  # -0.5 cos(pi t): 0.5 Hz, +-0.5 rad


def _back(name: str, middle: float, outer: float) -> tuple:
    """A parameter stepped to ``middle`` at 2 s and to ``outer`` at 4 s."""
    return ((2.0, {name: middle}), (4.0, {name: outer}))


def _mass(factor: float) -> dict[str, float]:
    """Link mass and inertia scaled together (a uniform link's J is proportional to m)."""
    return {"m": _JOINT.m * factor, "J": _JOINT.J * factor}


def _catalogue() -> dict[str, Run]:
    spec = spec_runs()
    out: dict[str, Run] = {}

    def add(name: str, run: Run, description: str, **changes: Any) -> None:
        full = f"antagonist-{name}"
        out[full] = dataclasses.replace(run, name=full, description=description, **changes)

    held = Run("", 6.0, Constant(0.8), Constant(0.8 * BAR))
    sine = Run("", 6.0, SINE, Constant(0.8 * BAR), window=1.0)
    mass = ((2.0, _mass(1.3)), (4.0, _mass(1.0)))
    add("step", spec["step"], "theta 0 -> 0.8 rad, C^3 step at 0.25 s over 0.5 s, 0.8 bar g held, 2 s")
    add("sine", sine, "theta_d = -0.5 cos(pi t), 0.8 bar g, 6 s, figures from 1 s")
    add("mass", held, "0.8 rad held at 0.8 bar g; link m and J x1.3 at 2 s, back at 4 s", steps=mass)
    add("mass-sine", sine, "the sine with the link m and J x1.3 at 2 s, back at 4 s", steps=mass)
    # at rest no valve flows, so a supply or temperature step shows only in motion: on the sine
    add("supply-low", dataclasses.replace(sine, p_bar=Constant(0.5 * BAR)),
        "the sine at 0.5 bar g; supply 3 -> 2 atm (202488 Pa) at 2 s, back at 4 s",
        steps=_back("ps", 202488.0, 3 * ATM))
    add("supply-high", sine, "the sine; supply 3 -> 5 atm at 2 s, back at 4 s",
        steps=_back("ps", 5 * ATM, 3 * ATM))
    add("temperature", sine, "the sine; gas 298 -> 318 K at 2 s, back at 4 s", steps=_back("T", 318.0, 298.0))
    for tag, thr, what in (("rate", {"omega_thr": 0.02 / _JOINT.r}, "rate threshold 0.02 m/s / r"),
                           ("low", {"tau_thr": 0.15 * _JOINT.r}, "torque threshold 0.15 N x r"),
                           ("high", {"tau_thr": 1.0 * _JOINT.r}, "torque threshold 1.0 N x r")):
        add(f"friction-{tag}", sine, f"the sine with Karnopp friction on the joint, {what}",
            params=thr, friction="karnopp")
    add("cocon", spec["cocon"],
        "0.5 rad held; mean pressure 0.4 -> 1.4 bar g at 0.5 s (over 0.3 s), back at 2 s; 3 s")
    add("fast", Run("", 2.0, SmoothStep(-0.4, 0.8, 0.25, 0.22), Constant(1.0 * BAR)),
        "theta -0.4 -> 0.8 rad in 0.22 s at 1.0 bar g: up to 0.83 of the torque authority")
    return out


#: the named runs of the antagonistic joint, name -> Run
ANTAGONIST_RUNS: dict[str, Run] = _catalogue()


def antagonist_run(name: str) -> Run:
    """The catalogue run called ``name``; an unknown name raises ``ValueError`` listing the names."""
    return resolve(name, ANTAGONIST_RUNS, Run, "unknown antagonist run {value!r}; valid names are {names}",
                   names=list(ANTAGONIST_RUNS))


#: the training sampler's ranges: angles [rad], move durations [s], sine amplitude [rad] and
#: frequency [Hz], mean gauge pressure [Pa], link-mass factor, supply pressure [Pa], gas temperature [K]
SAMPLER_RANGES: dict[str, tuple[float, float]] = {
    "theta": (-0.7, 0.7), "move": (0.3, 1.0), "amplitude": (0.05, 0.4), "frequency": (0.1, 0.8),
    "p_bar": (0.5 * BAR, 1.1 * BAR), "mass": (0.8, 1.3), "ps": (2.5 * ATM, 4.0 * ATM), "T": (288.0, 318.0),
}


def _feasible(run: Run, params: PMAParams, joint: ant.AntagonistParams, margin: float = 0.1 * BAR) -> bool:
    """Whether the flat pressures (J16) of the run's references stay inside [p0 + margin, ps - margin]
    at every 10 ms under the run's smallest supply and heaviest link."""
    t = np.arange(0.0, run.duration + 1e-9, 0.01)
    th, th1, th2, _ = run.theta(t)
    sigma = 2.0 * (params.p0 + run.p_bar(t)[0])
    ps = min([run.params.get("ps", params.ps)] + [c.get("ps", params.ps) for _, c in run.steps])
    heavy = max([1.0] + [c.get("m", joint.m) / joint.m for _, c in run.steps])
    jnt = joint.with_changes(m=joint.m * heavy, J=joint.J * heavy)
    p1, p2 = ant.flat_pressures(th, th1, th2, sigma, params, jnt)
    return bool(np.all(np.minimum(p1, p2) >= params.p0 + margin)
                and np.all(np.maximum(p1, p2) <= ps - margin))


def _draw(rng: np.random.Generator, duration: float) -> Run:
    lo = SAMPLER_RANGES
    u = lambda key: float(rng.uniform(*lo[key]))  # noqa: E731 - one draw from a named range
    theta: Reference
    if rng.random() < 0.5:  # one to three smooth moves
        parts: list[Reference] = [Constant(u("theta"))]
        last = parts[0].value
        for t0 in np.sort(rng.uniform(0.2, duration - 1.0, size=int(rng.integers(1, 4)))):
            new = u("theta")
            parts.append(SmoothStep(0.0, new - last, float(t0), u("move")))
            last = new
        theta = Sum(tuple(parts))
    else:
        amp = u("amplitude")
        centre = float(rng.uniform(lo["theta"][0] + amp, lo["theta"][1] - amp))
        theta = Sinusoid(centre, amp, 2 * math.pi * u("frequency"), float(rng.uniform(0, 2 * math.pi)))
    pb0, pb1 = u("p_bar"), u("p_bar")
    t_pb = float(rng.uniform(0.5, duration - 0.5))
    p_bar = Sum((Constant(pb0), SmoothStep(0.0, pb1 - pb0, t_pb, u("move"))))
    steps = []
    for name in ("mass", "ps", "T"):
        if rng.random() < 0.5:
            value = u(name)
            change = _mass(value) if name == "mass" else {name: value}
            steps.append((float(rng.uniform(0.5, duration - 0.5)), change))
    steps.sort(key=lambda s: s[0])
    return Run("antagonist-random", duration, theta, p_bar, steps=tuple(steps),
               description="a training run drawn by sample_run")


def sample_run(rng: np.random.Generator, duration: float = 4.0, params: PMAParams | None = None,
               joint: ant.AntagonistParams | None = None, tries: int = 100) -> Run:
    """A random training run: moves or a sine of the angle, a step of the mean pressure and, each
    with probability 1/2, a step of the link mass, the supply pressure and the temperature, within
    ``SAMPLER_RANGES``. Drawn again until the static pressures of its references stay inside the
    valves' range; never a catalogue run (it is drawn from continuous ranges, named
    ``antagonist-random``)."""
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration >= 2.0):
        raise ValueError(f"duration = {duration!r} s must be a finite number >= 2")
    params, joint = params or _TABLE, joint or _JOINT
    for _ in range(tries):
        run = _draw(rng, float(duration))
        if _feasible(run, params, joint):
            return run
    raise ValueError(f"no feasible run in {tries} draws; widen the supply pressure or narrow SAMPLER_RANGES")


class RunSampler:
    """What the antagonist env's ``scenario`` may be besides a ``Run``: a run drawn at each reset
    (``params`` / ``joint``: the env's base parameters, for the feasibility check)."""

    name = "sampler"

    def sample(self, rng: np.random.Generator, params: PMAParams | None = None,
               joint: ant.AntagonistParams | None = None) -> Run:
        raise NotImplementedError


class TrainingRuns(RunSampler):
    """``sample_run`` at each reset: the training sampler (runs of ``duration`` seconds)."""

    name = "random"

    def __init__(self, duration: float = 4.0) -> None:
        self.duration = duration

    def sample(self, rng: np.random.Generator, params: PMAParams | None = None,
               joint: ant.AntagonistParams | None = None) -> Run:
        return sample_run(rng, self.duration, params, joint)


class FixedRuns(RunSampler):
    """``runs[0], runs[1], ...`` in turn at each reset (a fixed evaluation set)."""

    name = "fixed-set"

    def __init__(self, runs: list[Run]) -> None:
        if not runs or not all(isinstance(r, Run) for r in runs):
            raise ValueError(f"FixedRuns needs a non-empty list of Runs, got {runs!r}")
        self.scenarios, self._i = list(runs), 0

    @classmethod
    def drawn(cls, sampler: RunSampler, n: int, seed: int, name: str = "eval") -> FixedRuns:
        """``n`` runs drawn once from ``sampler`` with a generator seeded by ``seed``, renamed."""
        rng = np.random.default_rng(seed)
        return cls([dataclasses.replace(sampler.sample(rng), name=f"{name}-{i}") for i in range(n)])

    def sample(self, rng: np.random.Generator, params: PMAParams | None = None,
               joint: ant.AntagonistParams | None = None) -> Run:
        run = self.scenarios[self._i % len(self.scenarios)]
        self._i += 1
        return run


def catalogue(plant: str = "antagonist") -> dict[str, Run]:
    """The named runs (``ANTAGONIST_RUNS``); ``plant`` for the table of kinds' common call."""
    return dict(ANTAGONIST_RUNS)


def make_sampler(plant: str = "antagonist", kwargs: dict | None = None) -> TrainingRuns:
    """The training sampler with ``kwargs`` (``duration``; YAML ``scenario:``)."""
    return TrainingRuns(**(kwargs or {}))


def evaluation_set(sampler: RunSampler, n: int, seed: int) -> FixedRuns:
    """``n`` runs drawn once from ``sampler`` (``FixedRuns.drawn``), run in turn at each reset."""
    return FixedRuns.drawn(sampler, n, seed)


__all__ = ["ANTAGONIST_RUNS", "SAMPLER_RANGES", "FixedRuns", "RunSampler", "TrainingRuns", "antagonist_run",
           "catalogue", "evaluation_set", "make_sampler", "sample_run"]
