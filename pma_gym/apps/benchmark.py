"""``pma-gym benchmark``: every policy on every scenario, the same metrics, one table.

Policies: the flatness controller with oracle and with nominal knowledge, the cascaded PID, and
any trained agent folder (``--agent DIR``, ``train.agent.AgentPolicy``). Every run uses the
1 ms env (``dt = 0.001``); an agent acting every 10 ms holds its action for 10 steps, so the
metrics of every policy are computed on the same 1 ms grid (``pma_gym.metrics``).

Scenarios: the thesis ones (deterministic: a deterministic policy gives the same run for every
seed, so each is run once) and the held-out ones of ``pma_gym.scenarios.benchmark`` (drawn from
the seed, run once per seed). The ``nominal`` flatness controller believes ``nominal_params(scenario)``
(the held-out set's design values, else the scenario's initial values); the PID's feed-forward
keeps the parameters it was tuned at (``baselines.pid.NOMINAL``: 1.0 kg length, 0.75 kg joint).

``--params F`` (a YAML of parameter overrides, e.g. the ``params.yaml`` of ``pma-gym identify``)
replaces Table 4.1 as the base under every scenario: each scenario's own parameters still apply on
top (the env warns where they override the file's), the oracle flatness controller reads the
plant's parameters as always, and the nominal one believes the file's values plus its scenario's
nominal ones (``nominal_params(scenario, base)``): a user's fitted model as its knowledge.

Outputs in ``--out``: ``runs.csv`` (one row per run), ``summary.csv`` (mean, std, n per policy
and scenario), ``benchmark.md`` (tables: policies as rows, scenarios grouped as columns, best
per column in bold), ``trajectories_<scenario>.png`` and ``rms_by_scenario.png``.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines import specs as baseline_specs
from pma_gym.apps import benchmark_pair as pair
from pma_gym.apps import stats as seed_report
from pma_gym.apps.tables import write_csv
from pma_gym.evaluation import RMS_FROM, SIM_DT, run_one
from pma_gym.params import PMAParams
from pma_gym.plants import PLANTS
from pma_gym.scenarios import HELD_OUT

BASELINES = ("flatness-oracle", "flatness-nominal", "pid")
#: the plant whose thesis scenarios carry the first target (the oracle ratio)
TARGET_PLANT = "joint"
#: the leading columns of runs.csv
RUN_COLUMNS = ("policy", "scenario", "plant", "seed", "control_period")
THESIS_DEFAULT = tuple(f"thesis-{k}" for k in range(2, 16))
DEFAULT_SCENARIOS = THESIS_DEFAULT + tuple(HELD_OUT)
QUICK_SCENARIOS = ("thesis-6", "mismatch-mass-heavy")
MARKER = "benchmark.md"  # every complete output holds it (pma_gym.output)
#: what else the benchmark writes (replaced as a whole; other files in --out, e.g. a README, are kept)
OWNED = ("runs.csv", "summary.csv", "trajectories_*.png", "rms_by_scenario.png")
#: (key, column title, lower is better) of the Markdown tables, in order
TABLE_METRICS = (
    ("rms_error_from_0.5s", "RMS tracking error for t >= 0.5 s", True),
    ("rms_error_after_onset", "RMS tracking error after onset (NaN: never settled)", True),
    ("max_peak_error", "largest |error| at a parameter step (max over steps)", True),
    ("max_recovery_time", "slowest recovery after a parameter step [s] (NaN: not recovered)", True),
    ("onset_time", "onset time [s]", True),
    ("rms_u", "RMS voltage [V]", True),
    ("total_variation_u", "total variation of U [V] (smoothness)", True),
    ("stick_fraction", "stick fraction", None),
    ("terminated", "fraction of runs terminated early", True),
)


def scenario_names(names: Iterable[str] | None) -> list[str]:
    """Validate scenario names (thesis catalogue, held-out set or the antagonistic joint's runs);
    ``None`` gives the default suite."""
    from pma_gym.scenarios import THESIS_SCENARIOS

    names = list(DEFAULT_SCENARIOS if names is None else names)
    valid = list(THESIS_SCENARIOS) + list(HELD_OUT) + list(pair.scenarios())
    bad = [n for n in names if n not in valid]
    if bad:
        raise ValueError(f"unknown benchmark scenario(s) {bad}; valid names are {valid}")
    return names


def resolve(name: str, seed: int) -> Any:
    """The concrete ``Scenario`` for ``name`` and ``seed`` (held-out ones are drawn from the seed);
    the antagonistic joint's ``Run`` for one of its names."""
    from pma_gym.scenarios import THESIS_SCENARIOS

    if name in pair.scenarios():
        return pair.scenarios()[name]
    if name in HELD_OUT:
        return HELD_OUT[name].sample(np.random.default_rng(seed))
    return THESIS_SCENARIOS[name]


def plant_of(name: str, seed: int) -> str:
    """The plant kind the scenario ``name`` runs on."""
    return pair.KIND.name if name in pair.scenarios() else resolve(name, seed).plant


def seeded(name: str) -> bool:
    """Whether the scenario depends on the seed (the thesis ones do not)."""
    return name in HELD_OUT


class PolicySpec:
    """A policy by name: a baseline in ``BASELINES`` or an agent folder; built per scenario."""

    def __init__(self, spec: str, which: str = "best", trust_pickle: bool = False) -> None:
        self.spec, self.which, self.trust_pickle = spec, which, trust_pickle
        self._agent = None
        if baseline_specs.is_baseline(spec):  # also NAME@10ms and tuned baselines (baseline_specs)
            cfg = baseline_specs.parse(spec)
            self.label, self.plant, self.control_period = cfg.label, None, cfg.control_period or SIM_DT
        else:
            from train.agent import agent_files, load_config
            from train.extra import require_train_extra

            cfg = load_config(spec)  # raises FileNotFoundError naming the folder
            require_train_extra("a trained agent")  # before the first run (the specs are built before any)
            agent_files(spec, which, trust_pickle)  # the checkpoint and its normalisation, before any run
            self.label = Path(spec).name
            self.plant = cfg.get("plant")
            self.control_period = float(cfg["hyperparams"].get("control_period", 0.01))

    def applies_to(self, plant: str) -> bool:
        if self.plant is None:  # a baseline: the one-muscle ones, or those of the pair's own
            return PLANTS[plant].one_muscle or self.spec in pair.BASELINES
        return self.plant == plant

    def build(self, scenario: Any, base: Any = None) -> Any:
        if self.plant is None and not PLANTS[_plant(scenario)].one_muscle:
            return pair.baseline(self.spec)
        if self.plant is None:  # a baseline; the PID's feed-forward keeps its tuning point
            # (baselines.pid.NOMINAL): given the thesis-2..5 initial 1.5 kg it leaves the working
            # range within 0.08 s
            return baseline_specs.build(self.spec, scenario, base)
        if self._agent is None:
            from train.agent import AgentPolicy

            self._agent = AgentPolicy(self.spec, which=self.which, trust_pickle=self.trust_pickle)
        return self._agent


def _plant(scenario: Any) -> str:
    """The plant kind of a resolved scenario: a one-muscle ``Scenario`` names it, a ``Run`` is the pair's."""
    return getattr(scenario, "plant", pair.KIND.name)


_WORKER_SPECS: dict[tuple[str, str, bool], PolicySpec] = {}


def _run_task(task: tuple) -> tuple[dict, Any]:
    """One run (in any process): (policy spec, which, trust pickle, scenario, seed, keep trajectory,
    base parameter overrides as (name, value) pairs) -> (row, traj)."""
    spec_name, which, trust, name, seed, want, base = task
    params = dict(base)
    spec = _WORKER_SPECS.get((spec_name, which, trust))
    if spec is None:
        spec = _WORKER_SPECS[(spec_name, which, trust)] = PolicySpec(spec_name, which, trust)
    scenario = resolve(name, seed)
    t0 = time.perf_counter()
    policy = spec.build(scenario, PMAParams().with_changes(**params))
    if PLANTS[_plant(scenario)].one_muscle:
        row, traj = run_one(policy, scenario, seed, params)
    else:
        row, traj = pair.run_one(policy, scenario, seed, params), None
    row.update(policy=spec.label, scenario=name, plant=_plant(scenario), seed=seed,
               control_period=spec.control_period, wall_s=time.perf_counter() - t0)
    return row, (traj if want else None)


def run_benchmark(
    policies: Sequence[str],
    scenarios: Sequence[str],
    seeds: Sequence[int],
    which: str = "best",
    keep: str | Sequence[str] | None = None,
    progress: bool = True,
    jobs: int = 1,
    trust_pickle: bool = False,
    params: dict[str, float] | None = None,
) -> tuple[list[dict], dict[str, Any]]:
    """All runs: ([row per run], {policy label: Trajectory on scenario ``keep``, first seed}); with
    several ``keep`` scenarios: {scenario: {policy label: Trajectory}}.

    ``jobs > 1`` spreads the runs over that many processes; the rows come back in plan order, and
    every run is the same as in one process (each builds its policy and env from scratch).
    ``params``: overrides of Table 4.1 under every scenario (module docstring, ``--params``).
    """
    from tqdm import tqdm

    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r} is not allowed; it must be an integer >= 1")
    if not policies:
        raise ValueError("no policy to benchmark: name at least one baseline or --agent folder")
    if not seeds:
        raise ValueError("seeds: at least one seed is needed")
    specs = [PolicySpec(p, which, trust_pickle) for p in policies]
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policies {list(policies)} give duplicate labels {labels}; rename a folder")
    plan = []
    for name in scenario_names(scenarios):
        plant = plant_of(name, int(seeds[0]))
        for spec in specs:
            if not spec.applies_to(plant):
                continue
            for seed in (seeds if seeded(name) else seeds[:1]):
                plan.append((spec.spec, which, trust_pickle, name, int(seed), False))
    keeps = [keep] if isinstance(keep, str) else list(keep or [])
    base = tuple(sorted((params or {}).items()))
    plan = [(*task[:5], task[3] in keeps and task[4] == int(seeds[0]), base) for task in plan]
    bar = tqdm(total=len(plan), desc="benchmark", unit="run", disable=not progress)
    results = []
    with bar:  # closed before an interruption's message is printed
        if jobs == 1:
            for task in plan:
                results.append(_run_task(task))
                bar.update()
        else:
            from pma_gym.output import worker_pool

            with worker_pool(jobs) as pool:
                for res in pool.map(_run_task, plan):
                    results.append(res)
                    bar.update()
    rows, kept = [], {}
    for row, traj in results:
        rows.append(row)
        if traj is not None:
            kept.setdefault(row["scenario"], {})[row["policy"]] = traj
    return rows, (kept.get(keep, {}) if isinstance(keep, str) else kept)


def aggregate(rows: Sequence[dict], keys: Sequence[str]) -> dict[tuple[str, str], dict[str, tuple]]:
    """(policy, scenario) -> metric -> (mean, std, n) over the runs (seeds); NaNs are skipped in the
    mean and counted out of n (n = number of finite values); std is the population std (0 for one run)."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["policy"], r["scenario"]), []).append(r)
    out: dict[tuple[str, str], dict[str, tuple]] = {}
    for key, rs in groups.items():
        stats = {}
        for k in keys:
            vals = np.array([float(r.get(k, math.nan)) for r in rs], dtype=float)
            fin = vals[np.isfinite(vals)]
            stats[k] = (float(np.mean(fin)), float(np.std(fin)), int(fin.size)) if fin.size \
                else (math.nan, math.nan, 0)
        stats["runs"] = (float(len(rs)), 0.0, len(rs))
        out[key] = stats
    return out


def best_per_column(
    agg: dict[tuple[str, str], dict[str, tuple]], policies: Sequence[str], scenario: str, key: str,
    lower: bool = True,
) -> set[str]:
    """Policies whose mean of ``key`` on ``scenario`` is the best (ties all marked)."""
    vals = {p: agg[(p, scenario)][key][0] for p in policies if (p, scenario) in agg}
    fin = {p: v for p, v in vals.items() if np.isfinite(v)}
    if not fin:
        return set()
    target = min(fin.values()) if lower else max(fin.values())
    return {p for p, v in fin.items() if math.isclose(v, target, rel_tol=1e-9, abs_tol=0.0)}


def _fmt(mean: float, std: float, n: int, runs: int) -> str:
    if not np.isfinite(mean):
        return "NaN" if runs else "—"
    s = f"{mean:.3g}"
    if runs > 1:
        s += f" ± {std:.2g}"
    if 0 < n < runs:
        s += f" ({n}/{runs})"
    return s


def group_of(name: str, plant: str) -> str:
    if name in HELD_OUT:
        return "held-out"
    return f"thesis {plant}" if PLANTS[plant].one_muscle else f"{plant} runs"


def markdown(
    rows: Sequence[dict], periods: dict[str, float], seeds: Sequence[int], command: str = "",
) -> str:
    """The benchmark tables (one per metric of ``TABLE_METRICS``) as Markdown."""
    keys = [k for k, _, _ in TABLE_METRICS]
    agg = aggregate(rows, keys)
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    scen_plant = {r["scenario"]: r["plant"] for r in rows}
    scenarios = list(scen_plant)
    lines = [
        "Generated by `pma-gym benchmark`" + (f": `{command}`" if command else "") + ".",
        "",
        f"Each cell: mean ± std over seeds {list(seeds)} on the held-out scenarios (drawn from the seed); "
        "the thesis scenarios are deterministic, and so is every policy here (agents act "
        "deterministically), so they are run once. `—`: the policy does not apply to that plant. "
        "**Bold**: best in the column. Every policy is simulated and scored on the same 1 ms grid; "
        "`period` is the interval at which the policy chooses a new voltage.",
        "",
    ]
    groups = list(dict.fromkeys(group_of(s, scen_plant[s]) for s in scenarios))
    for key, title, lower in TABLE_METRICS:
        lines += [f"### {title}", ""]
        for g in groups:
            cols = [s for s in scenarios if group_of(s, scen_plant[s]) == g
                    and any(np.isfinite(agg[(p, s)][key][0]) for p in policies if (p, s) in agg)]
            if not cols:  # e.g. step metrics on scenarios without parameter steps
                continue
            lines.append(f"**{g}**")
            lines.append("")
            lines.append("| policy | period | " + " | ".join(cols) + " |")
            lines.append("|---|---|" + "---|" * len(cols))
            best = {s: (best_per_column(agg, policies, s, key, lower) if lower is not None else set())
                    for s in cols}
            for p in policies:
                cells = []
                for s in cols:
                    if (p, s) not in agg:
                        cells.append("—")
                        continue
                    mean, std, n = agg[(p, s)][key]
                    txt = _fmt(mean, std, n, agg[(p, s)]["runs"][2])
                    cells.append(f"**{txt}**" if p in best[s] else txt)
                lines.append(f"| {p} | {periods[p] * 1e3:g} ms | " + " | ".join(cells) + " |")
            lines.append("")
    return "\n".join(lines)


def targets(rows: Sequence[dict], key: str = "rms_error_from_0.5s") -> str:
    """The benchmark's two targets as Markdown, per policy: (1) its RMS error over the oracle flatness
    controller's on each thesis joint scenario (target: <= 2); (2) on the model-mismatch scenarios,
    its RMS error over the nominal flatness controller's (target for the residual agent: < 1).
    ``worst``/``mean``: of the per-scenario ratios; ``pooled``: summed RMS over the reference's summed RMS."""
    agg = aggregate(rows, [key])
    policies = [p for p in dict.fromkeys(r["policy"] for r in rows) if p != "flatness-oracle"]
    scen_plant = {r["scenario"]: r["plant"] for r in rows}
    lines = []
    for title, ref, cols, limit in (
        ("RMS error / flatness-oracle's, thesis joint scenarios (target <= 2)", "flatness-oracle",
         [s for s, pl in scen_plant.items() if pl == TARGET_PLANT and s not in HELD_OUT], 2.0),
        ("RMS error / flatness-nominal's, model-mismatch scenarios (target for the residual agent < 1)",
         "flatness-nominal", [s for s in scen_plant if s.startswith("mismatch-")], 1.0),
    ):
        if not cols or not any((ref, s) in agg for s in cols):
            continue
        lines += [f"### {title}", "",
                  "| policy | " + " | ".join(cols) + " | worst | mean | pooled | all met |",
                  "|---|" + "---|" * (len(cols) + 4)]
        for p in policies:
            if p == ref:
                continue
            ratios = []
            for s in cols:
                if (p, s) in agg and (ref, s) in agg:
                    ratios.append(agg[(p, s)][key][0] / agg[(ref, s)][key][0])
                else:
                    ratios.append(math.nan)
            fin = [r for r in ratios if np.isfinite(r)]
            if not fin:
                continue
            strict = ref == "flatness-nominal"  # "beats" nominal: strictly below; "within 2x": at most
            ok = len(fin) == len(ratios) and all(r < limit if strict else r <= limit for r in fin)
            cells = [f"{r:.2f}" if np.isfinite(r) else "—" for r in ratios]
            both = [s for s in cols if (p, s) in agg and (ref, s) in agg]
            pooled = sum(agg[(p, s)][key][0] for s in both) / sum(agg[(ref, s)][key][0] for s in both)
            lines.append(f"| {p} | " + " | ".join(cells) + f" | {max(fin):.2f} | {float(np.mean(fin)):.2f}"
                         f" | {pooled:.2f} | {'yes' if ok else 'no'} |")
        lines.append("")
    return "\n".join(lines)


def write_summary(path: Path, rows: Sequence[dict]) -> None:
    keys = [k for k, _, _ in TABLE_METRICS]
    agg = aggregate(rows, keys)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["policy", "scenario", "runs"] + [f"{k}_{s}" for k in keys for s in ("mean", "std", "n")])
        for (p, s), st in agg.items():
            w.writerow([p, s, st["runs"][2]] + [v for k in keys for v in st[k]])


def plot_trajectories(path: Path, trajs: dict[str, Any], scenario: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for i, (label, tr) in enumerate(trajs.items()):
        if i == 0:
            ax[1].plot(tr.t, tr.y_ref, "k--", lw=1, label="reference")
        ax[0].plot(tr.t, tr.u, lw=0.8, label=label)
        ax[1].plot(tr.t, tr.y, lw=1, label=label)
        ax[2].plot(tr.t, tr.error, lw=1, label=label)
        ax[3].plot(tr.t, tr.p / 1e5, lw=1, label=label)
    unit = "rad" if scenario in HELD_OUT or any(np.max(t.y) > 0.5 for t in trajs.values()) else "m"
    for a, lab in zip(ax, ("U [V]", f"output [{unit}]", f"error y - y_d [{unit}]", "p [bar]"), strict=True):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[1].legend(fontsize=8, ncol=2)
    ax[-1].set_xlabel("t [s]")
    ax[0].set_title(f"all policies on {scenario} (1 ms grid)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_rms(path: Path, rows: Sequence[dict]) -> None:
    """Bar chart of the RMS error per scenario: one panel per plant present (width by its number of
    scenarios), one bar per policy, the legend below the panels so it covers no bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = "rms_error_from_0.5s"
    agg = aggregate(rows, [key])
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    scen_plant = {r["scenario"]: r["plant"] for r in rows}
    panels = [(pl, u, [s for s, p in scen_plant.items() if p == pl])
              for pl, u in (("length", "m"), ("joint", "rad"), (pair.KIND.name, pair.ANGLE_UNIT))]
    panels = [x for x in panels if x[2]]
    ncols = sum(len(c) for _, _, c in panels)
    width_in, height_in = max(5.0, 0.75 * ncols + 2.5 * len(panels)), 5.5
    fig, axes = plt.subplots(1, len(panels), figsize=(width_in, height_in),
                             gridspec_kw={"width_ratios": [len(c) for _, _, c in panels]}, squeeze=False)
    colours = {p: f"C{i % 10}" for i, p in enumerate(policies)}
    for ax, (plant, unit, cols) in zip(axes[0], panels, strict=True):
        here = [p for p in policies if any((p, s) in agg for s in cols)]
        width = 0.8 / max(1, len(here))
        x = np.arange(len(cols))
        for i, p in enumerate(here):
            m = [agg.get((p, s), {key: (np.nan, np.nan, 0)})[key] for s in cols]
            ax.bar(x + i * width, [v[0] for v in m], width, yerr=[v[1] for v in m], label=p, color=colours[p])
        ax.set_xticks(x + 0.4 - width / 2, cols, rotation=60, ha="right", fontsize=8)
        ax.set_xlim(-0.1 - width / 2, len(cols) - 0.1 - width / 2)  # bars span x + [-w/2, 0.8 - w/2]
        ax.set_yscale("log")
        ax.set_ylabel(f"RMS error, t >= {RMS_FROM} s [{unit}]")
        ax.set_title(f"{plant} scenarios")
        ax.grid(alpha=0.3, axis="y")
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[p]) for p in policies]
    ncol = max(1, min(len(policies), int(width_in / 1.9)))
    rows_in = 0.1 + 0.22 * math.ceil(len(policies) / ncol)  # the legend's height [in]
    fig.legend(handles, policies, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, rows_in / height_in, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


TRUST = ("An agent folder is code, not data: its SB3 zip and config are read without unpickling, but "
         "the network weights go through torch.load (weights_only) and a vecnormalize*.pkl of an older "
         "folder would be unpickled (only with --trust-pickle). Load only folders you made or trust.")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "benchmark", help="evaluate controllers and trained agents on the scenario suite",
        description="Run flatness (oracle, nominal), PID and trained agents on thesis and held-out "
                    "scenarios; write CSV, a Markdown table and plots. " + TRUST,
    )
    p.add_argument("--agent", nargs="+", action="extend", default=[], metavar="DIR",
                   help="trained agent folder(s) (`pma-gym train --out DIR`) or a `pma-gym sweep` folder "
                        "(its trials); may be repeated. Only folders you made or trust (see above)")
    p.add_argument("--trust-pickle", action="store_true",
                   help="read an agent's legacy vecnormalize*.pkl (unpickling runs any code it holds); "
                        "`python -m train.norm DIR` converts it to JSON once instead")
    p.add_argument("--baselines", nargs="+", default=list(BASELINES), metavar="NAME",
                   help=f"{list(BASELINES)}, NAME@10ms (zero-order hold at that period) or a "
                        "`pma-gym sweep --kind baseline` folder (default: the three at 1 ms)")
    p.add_argument("--scenarios", nargs="+", default=None,
                   help="default: thesis-2..15 + held-out; the antagonistic joint's runs (antagonist-*) run "
                        "its flatness controllers, its PID and agents trained on it")
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2],
                   help="seeds of the held-out scenarios, which draw their plants (default 0 1 2; a thesis "
                        "scenario runs once)")
    p.add_argument("--which", default="best", choices=("best", "final"),
                   help="agent checkpoint (default best)")
    p.add_argument("--plot-scenario", nargs="+", default=None,
                   help="trajectory plot(s), scenarios of the run (default thesis-7, else the first)")
    p.add_argument("--out", default="out/benchmark",
                   help="output folder, replaced as a whole when the run completes (default out/benchmark)")
    p.add_argument("--quick", action="store_true", help=f"only {list(QUICK_SCENARIOS)}, one seed")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--jobs", type=int, default=1,
                   help="worker processes (each run is independent; default 1)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--params", default=None, metavar="FILE",
                   help="YAML of the plant's parameters (e.g. `pma-gym identify`'s params.yaml) under every "
                        "scenario; the nominal flatness controller believes them too")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import sys

    from pma_gym.output import atomic_output_dir, check_output_dir, plural
    from pma_gym.paramfile import load_params

    params = load_params(args.params)  # before any run
    scenarios = list(QUICK_SCENARIOS) if args.quick else args.scenarios
    seeds = args.seeds[:1] if args.quick else args.seeds
    names = scenario_names(scenarios)
    if args.plot_scenario is None:
        keep = [s for s in ("thesis-7",) if s in names] or names[:1]
    else:
        bad = [s for s in args.plot_scenario if s not in names]
        if bad:
            raise ValueError(f"--plot-scenario {bad} not among the scenarios run; valid are {names}")
        keep = list(args.plot_scenario)
    agents = seed_report.expand_agents(args.agent)  # a sweep folder stands for its trials
    policies = list(args.baselines) + agents
    check_output_dir(args.out, MARKER)  # before any run
    specs = {p: PolicySpec(p, args.which, args.trust_pickle) for p in policies}  # agent folders fail here
    periods = {s.label: s.control_period for s in specs.values()}
    command = "pma-gym " + " ".join(sys.argv[1:]) if sys.argv[0].endswith("pma-gym") else ""
    with atomic_output_dir(args.out, MARKER, OWNED) as out:
        t0 = time.perf_counter()
        rows, kept = run_benchmark(policies, names, seeds, args.which, keep, progress=not args.no_progress,
                                   jobs=args.jobs, trust_pickle=args.trust_pickle, params=params)
        wall = time.perf_counter() - t0
        write_csv(out / "runs.csv", rows, first=RUN_COLUMNS)
        write_summary(out / "summary.csv", rows)
        md = markdown(rows, periods, seeds, command)
        md += "\n## Targets\n\n" + targets(rows)
        md += seed_report.section(rows, agents, out)  # empty unless a configuration has >= 2 seeds
        md += f"\n{plural(len(rows), 'run')} in {wall:.0f} s wall time.\n"
        (out / MARKER).write_text(md)
        if not args.no_plots:
            for name, trajs in kept.items():
                plot_trajectories(out / f"trajectories_{name}.png", trajs, name)
            plot_rms(out / "rms_by_scenario.png", rows)
    print(md)
    print(f"wrote {args.out}/runs.csv, summary.csv, {MARKER}" + ("" if args.no_plots else " and plots"))
    return 0
