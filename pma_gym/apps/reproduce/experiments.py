"""The thesis experiments of ``pma-gym reproduce``: the catalogue, the runs and their measured figures.

Comparison runs that some claims need (exp 8-11 against the same run without the parameter
steps; exp 3 against exp 2; exp 13-15 against exp 12) are added to the thesis scenarios here.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from pma_gym.metrics import summarize
from pma_gym.plants import PLANTS
from pma_gym.rollout import Trajectory
from pma_gym.scenarios import THESIS_SCENARIOS, Scenario

HOLD = 0.1  # s, how long the error must stay inside the band to count as settled
COMPARISON_STEPS = (3.0, 6.0)


@dataclass(frozen=True)
class Experiment:
    """One thesis experiment: its runs (scenario keys) and the figure it reproduces."""

    number: int
    figure: str
    runs: tuple[str, ...]
    needs: tuple[str, ...] = ()  # extra runs its claims compare against

    @property
    def name(self) -> str:
        return f"thesis-{self.number}"


def _experiments() -> list[Experiment]:
    out = [Experiment(1, "5.2", ("thesis-1-0.5kg", "thesis-1-1.0kg", "thesis-1-1.5kg"))]
    # the F_thr claim of 14 and 15 compares 14, 12 and 15
    needs = {3: ("thesis-2",), 4: ("thesis-2",), 8: ("nominal-8",), 9: ("nominal-8",),
             10: ("nominal-10",), 11: ("nominal-8",), 13: ("thesis-12",),
             14: ("thesis-12", "thesis-15"), 15: ("thesis-14", "thesis-12")}
    for n in range(2, 16):
        scen = THESIS_SCENARIOS[f"thesis-{n}"]
        fig = scen.description.split()[1] if scen.description.startswith("Fig.") else ""
        out.append(Experiment(n, fig, (f"thesis-{n}",), needs.get(n, ())))
    return out


EXPERIMENTS: tuple[Experiment, ...] = tuple(_experiments())


def run_scenarios() -> dict[str, Scenario]:
    """Every scenario the reproduction may run, by key: the thesis ones and the comparison runs."""
    out: dict[str, Scenario] = dict(THESIS_SCENARIOS)
    for key, base in (("nominal-8", "thesis-8"), ("nominal-10", "thesis-10")):
        s = THESIS_SCENARIOS[base]
        out[key] = dataclasses.replace(s, name=key, schedule=(), description=f"{base} without steps")
    return out


def select(only: Sequence[str] | None) -> list[Experiment]:
    """Experiments named by ``--only`` (``thesis-6``, ``6``, ``thesis-1-0.5kg``); all if None."""
    if not only:
        return list(EXPERIMENTS)
    chosen = []
    for item in only:
        key = item if item.startswith("thesis-") else f"thesis-{item}"
        hits = [e for e in EXPERIMENTS if e.name == key or key in e.runs]
        if not hits:
            valid = [e.name for e in EXPERIMENTS] + list(EXPERIMENTS[0].runs)
            raise ValueError(f"--only {item!r} names no thesis experiment; valid are {valid}")
        for e in hits:
            if e not in chosen:
                chosen.append(e)
    return sorted(chosen, key=lambda e: e.number)


def simulate(key: str, valve: str = "thesis") -> Trajectory:
    """One closed-loop run of the oracle flatness controller (module-level: picklable)."""
    from baselines.flatness import FlatnessController

    scen = run_scenarios()[key]
    env = PLANTS[scen.plant].env_class()(scenario=scen, valve=valve)
    from pma_gym.rollout import rollout

    return rollout(env, FlatnessController(plant=scen.plant, valve=valve))


def simulate_all(keys: Sequence[str], valve: str, jobs: int, progress: bool = True) -> dict[str, Trajectory]:
    """Run ``keys`` (in ``jobs`` processes when > 1) with a tqdm progress bar."""
    from tqdm import tqdm

    bar = tqdm(total=len(keys), desc="thesis runs", unit="run", disable=not progress, file=sys.stderr)
    out: dict[str, Trajectory] = {}
    with bar:  # closed before an interruption's message is printed
        if jobs <= 1 or len(keys) <= 1:
            for k in keys:
                bar.set_postfix_str(k)
                out[k] = simulate(k, valve)
                bar.update()
        else:
            from concurrent.futures import as_completed

            from pma_gym.output import worker_pool

            with worker_pool(jobs) as pool:
                futures = {pool.submit(simulate, k, valve): k for k in keys}
                for f in as_completed(futures):
                    out[futures[f]] = f.result()
                    bar.set_postfix_str(futures[f])
                    bar.update()
    return {k: out[k] for k in keys}


def summaries(trajs: dict[str, Trajectory]) -> dict[str, dict]:
    """``summarize`` of every run at its plant's band; exp 4 also at 1e-6 m (key ``thesis-4:fine``)."""
    scen = run_scenarios()
    out = {}
    for k, tr in trajs.items():
        # the runs without steps are measured at their base run's step times, to compare segments
        steps = COMPARISON_STEPS if k.startswith("nominal-") else None
        out[k] = summarize(tr, band=PLANTS[scen[k].plant].settling_band, hold=HOLD, step_times=steps)
        out[k].update(p_min_bar=float(tr.p.min()) / 1e5, p_max_bar=float(tr.p.max()) / 1e5,
                      end_time=float(tr.t[-1]), termination_reason=tr.termination_reason or "")
    if "thesis-4" in trajs:
        out["thesis-4:fine"] = summarize(trajs["thesis-4"], band=1e-6, hold=HOLD)
    return out
