"""Interval estimates over training seeds for ``pma-gym benchmark`` (rliable, Agarwal et al. 2021).

A *run* is one training seed of an agent configuration, a *task* one benchmark scenario. The
normalised score of a run on a task is

    score = RMS_reference / RMS_policy      (RMS tracking error for t >= 0.5 s)

(0 for a run that ends early: it left the working range), with the nominal flatness controller
as the reference (it knows what a plain agent can know: the design parameters, not the true ones),
so 1 is parity with it and higher is better. The benchmark's target quantity is its inverse, the
*ratio* RMS_policy / RMS_reference (lower is better; infinite for a run that ends early); its
interquartile mean (IQM, the 25 % trimmed mean over all runs x tasks) is reported with a
stratified-bootstrap 95 % interval, as are the score's IQM, performance profiles (fraction of
runs x tasks with score > tau) and the probability that a run of the agent scores higher than
each baseline on a random task. Baselines are deterministic: one run each.

Needs the ``stats`` extra (``rliable``, for its metric definitions); a one-line error names it where it is
missing.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

KEY = "rms_error_from_0.5s"
REFERENCE = "flatness-nominal"
STATS_PLANT = "joint"  # the statistics are over the thesis scenarios of this plant
REPS = 2000  # bootstrap resamples (rliable's default for profiles; CIs move in the 3rd digit)
SEED = 0  # bootstrap generator seed: the same rows give the same intervals


def _metrics():
    try:
        from rliable import metrics
    except ImportError as exc:
        raise ModuleNotFoundError(
            f"seed statistics need the stats extra ({exc}): pip install 'pma-gym[stats]'"
        ) from None
    return metrics


def mean_rms(rows: Sequence[Mapping], key: str = KEY) -> dict[tuple[str, str], float]:
    """(policy, scenario) -> mean of ``key`` over the runs (evaluation seeds) of that pair; a run that
    ended early (or has no value: it ended before t = 0.5 s) counts as infinite error, so its score
    is 0 and its ratio infinite, whatever part of the episode it ran."""
    acc: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        v = float(r[key])
        if float(r.get("terminated", 0.0) or 0.0) > 0 or not math.isfinite(v):
            v = math.inf
        acc.setdefault((r["policy"], r["scenario"]), []).append(v)
    return {k: float(np.mean(v)) for k, v in acc.items()}


def matrix(
    rows: Sequence[Mapping], policies: Sequence[str], scenarios: Sequence[str],
    reference: str | None = REFERENCE, inverse: bool = False, key: str = KEY,
) -> np.ndarray:
    """(len(policies) x len(scenarios)): RMS_reference / RMS_policy (``inverse``: its reciprocal, the
    ratio); ``reference=None``: the raw RMS. A missing pair raises, naming it."""
    m = mean_rms(rows, key)
    out = np.empty((len(policies), len(scenarios)))
    for i, p in enumerate(policies):
        for j, s in enumerate(scenarios):
            for name in (p,) if reference is None else (p, reference):
                if (name, s) not in m:
                    raise ValueError(f"no benchmark run of policy {name!r} on scenario {s!r}")
            v = m[(p, s)]
            if reference is not None:
                v = v / m[(reference, s)] if inverse else m[(reference, s)] / v
            out[i, j] = v
    return out


def stratified_bootstrap(
    func, *scores: np.ndarray, reps: int = REPS, seed: int = SEED, size: float = 0.95,
) -> tuple[np.ndarray, np.ndarray]:
    """(func(*scores), its percentile interval (2 x ...)) under rliable's stratified bootstrap:
    each resample redraws the runs of every task with replacement, independently per task and per
    matrix (runs x tasks each), and keeps the tasks. rliable's own ``StratifiedBootstrap`` is
    built on ``arch``'s ``random_state`` argument, which the arch releases that import next to
    pandas 3 no longer have, so the same resampling is written out here."""
    rng = np.random.default_rng(seed)
    scores = tuple(np.asarray(x, dtype=float) for x in scores)
    point = np.asarray(func(*scores), dtype=float)
    draws = np.empty((reps,) + point.shape)
    for k in range(reps):
        res = []
        for x in scores:
            idx = rng.integers(0, x.shape[0], size=x.shape)  # a run index per (run, task) cell
            res.append(np.take_along_axis(x, idx, axis=0))
        draws[k] = func(*res)
    alpha = 100 * (1 - size) / 2
    # an order statistic (no interpolation), so an infinite ratio (a run that ended early) stays inf
    return point, np.percentile(draws, [alpha, 100 - alpha], axis=0, method="inverted_cdf")


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean over all runs x tasks (rliable's ``aggregate_iqm``)."""
    return float(_metrics().aggregate_iqm(np.asarray(scores, dtype=float)))


def iqm_interval(scores: np.ndarray, reps: int = REPS) -> tuple[float, float, float]:
    """(IQM, low, high): the 95 % stratified-bootstrap interval over runs (tasks kept)."""
    point, ci = stratified_bootstrap(_metrics().aggregate_iqm, scores, reps=reps)
    return float(point), float(ci[0]), float(ci[1])


def per_task_intervals(values: np.ndarray, reps: int = REPS) -> np.ndarray:
    """(3 x tasks): mean over runs and its 95 % percentile-bootstrap interval, per task."""
    point, ci = stratified_bootstrap(lambda x: np.mean(x, axis=0), values, reps=reps)
    return np.vstack([point, ci])


def improvement_probability(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y) per task (ties count 1/2: the Mann-Whitney U over nx * ny), averaged over tasks;
    the statistic of rliable's ``probability_of_improvement``, vectorised over run pairs."""
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(gt + 0.5 * eq))


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = REPS) -> tuple[float, float, float]:
    """(P(X > Y), low, high): averaged over tasks, stratified bootstrap of both."""
    point, ci = stratified_bootstrap(improvement_probability, x, y, reps=reps)
    return float(point), float(ci[0]), float(ci[1])


def performance_profile(scores: Mapping[str, np.ndarray], taus: np.ndarray, reps: int = REPS):
    """({name: fraction of runs x tasks with score > tau}, {name: its 95 % interval (2 x taus)}),
    rliable's score distribution (``create_performance_profile``) with the bootstrap above."""
    taus = np.asarray(taus, dtype=float)

    def dist(x: np.ndarray) -> np.ndarray:
        return np.mean(x.reshape(-1, 1) > taus, axis=0)

    out = {k: stratified_bootstrap(dist, v, reps=reps) for k, v in scores.items()}
    return {k: v[0] for k, v in out.items()}, {k: v[1] for k, v in out.items()}


def seed_groups(folders: Sequence[str]) -> dict[str, list[str]]:
    """Agent folders that differ only in the training seed -> {configuration name: [labels]}, for
    configurations with at least two seeds. The name drops a trailing ``seedN`` / ``-seedN``.
    Folders of the same training settings holding the best model (``best_model.zip``) and holding
    only the final one are two configurations: the two checkpoints are not seeds of one."""
    import yaml

    from train.agent import load_config

    groups: dict[str, list[str]] = {}
    names: dict[str, str] = {}
    for f in folders:
        cfg = load_config(f)
        settings = {k: cfg.get(k) for k in ("algo", "env_id", "residual", "hyperparams")}
        settings["best model"] = (Path(f) / "best_model.zip").is_file()
        key = yaml.safe_dump(settings, sort_keys=True)
        label = Path(f).name
        groups.setdefault(key, []).append(label)
        stem = re.sub(r"[-_]?seed\d+$", "", label) or Path(f).resolve().parent.name
        names.setdefault(key, stem)
    return {names[k]: v for k, v in groups.items() if len(v) >= 2}


def _f(x: float) -> str:
    return f"{x:.3g}" if math.isfinite(x) else ("inf" if x == math.inf else "NaN")


def report(
    rows: Sequence[Mapping], groups: Mapping[str, Sequence[str]], baselines: Sequence[str],
    scenarios: Sequence[str], reference: str = REFERENCE, out: Path | None = None,
) -> str:
    """The Markdown section: per-scenario intervals, IQMs, probability of improvement, profiles.

    ``groups``: {configuration: [policy labels of its seeds]}; ``scenarios``: the tasks (the
    thesis joint scenarios in the benchmark). With ``out``, the performance profiles are also
    drawn to ``out / "performance_profile.png"``.
    """
    present = {r["policy"] for r in rows}
    baselines = [b for b in baselines if b in present]
    lines = [
        "## Statistics over training seeds", "",
        f"Score of a run on a scenario: {reference}'s RMS error (t >= 0.5 s) / the policy's (higher is "
        f"better, 1 = parity); ratio: its inverse. Tasks: {', '.join(scenarios)}. Intervals: 95 %, "
        f"bootstrap over the training seeds ({REPS} resamples; rliable's stratified bootstrap for the "
        "aggregates). Baselines are deterministic (one run).", "",
    ]
    scores = {b: matrix(rows, [b], scenarios, reference) for b in baselines}
    ratios = {b: matrix(rows, [b], scenarios, reference, inverse=True) for b in baselines}
    for name, labels in groups.items():
        raw = matrix(rows, labels, scenarios, None)
        lines += [f"### {name} ({len(labels)} seeds: {', '.join(labels)})", "",
                  "| scenario | RMS mean [95 % CI] | ratio to " + reference + " mean [95 % CI] "
                  "| ratio to flatness-oracle (mean / worst seed) "
                  "| worst seed's ratio to " + reference + " |",
                  "|---|---|---|---|---|"]
        rat = matrix(rows, labels, scenarios, reference, inverse=True)
        rms_ci, rat_ci = per_task_intervals(raw), per_task_intervals(rat)
        orc = (matrix(rows, labels, scenarios, "flatness-oracle", inverse=True)
               if "flatness-oracle" in present else np.full((1, len(scenarios)), math.nan))
        for j, s in enumerate(scenarios):
            lines.append(f"| {s} | {_f(rms_ci[0, j])} [{_f(rms_ci[1, j])}, {_f(rms_ci[2, j])}] "
                         f"| {_f(rat_ci[0, j])} [{_f(rat_ci[1, j])}, {_f(rat_ci[2, j])}] "
                         f"| {_f(orc[:, j].mean())} / {_f(orc[:, j].max())} "
                         f"| {_f(rat[:, j].max())} |")
        scores[name] = matrix(rows, labels, scenarios, reference)
        ratios[name] = rat
        mine = [r for r in rows if r["policy"] in labels]
        ended = sorted({f"{r['policy']} on {r['scenario']}" for r in mine if float(r.get("terminated", 0))})
        lines += ["", f"Early terminations: {sum(float(r.get('terminated', 0)) > 0 for r in mine)} of "
                  f"{len(mine)} runs (every scenario of the benchmark)" + (f": {', '.join(ended)}" if ended
                                                                         else "") + ".", ""]
    lines += ["### Aggregates", "",
              "| policy | runs | IQM of the ratio [95 % CI] | IQM of the score [95 % CI] |",
              "|---|---|---|---|"]
    for name in list(groups) + baselines:
        r, s = iqm_interval(ratios[name]), iqm_interval(scores[name])
        lines.append(f"| {name} | {ratios[name].shape[0]} | {_f(r[0])} [{_f(r[1])}, {_f(r[2])}] "
                     f"| {_f(s[0])} [{_f(s[1])}, {_f(s[2])}] |")
    lines += ["", "### Probability of improvement (a run's score higher than the baseline's, averaged "
              "over tasks)", "", "| configuration | over | P [95 % CI] |", "|---|---|---|"]
    for name in groups:
        for b in baselines:
            p = probability_of_improvement(scores[name], scores[b])
            lines.append(f"| {name} | {b} | {p[0]:.2f} [{p[1]:.2f}, {p[2]:.2f}] |")
    taus = np.geomspace(0.05, 20.0, 41)
    prof, prof_ci = performance_profile(scores, taus)
    lines += ["", "### Performance profile (fraction of runs x tasks with score > tau)", "",
              "| policy | " + " | ".join(f"tau={t:g}" for t in (0.25, 0.5, 1.0, 2.0)) + " |",
              "|---|" + "---|" * 4]
    for name in scores:
        fr = [float(np.mean(scores[name] > t)) for t in (0.25, 0.5, 1.0, 2.0)]
        lines.append(f"| {name} | " + " | ".join(f"{v:.2f}" for v in fr) + " |")
    lines.append("")
    if out is not None:
        _plot_profiles(Path(out) / "performance_profile.png", taus, prof, prof_ci, reference)
        lines += ["Profiles with their intervals: `performance_profile.png`.", ""]
    return "\n".join(lines)


def _plot_profiles(path: Path, taus: np.ndarray, prof: Mapping, ci: Mapping, reference: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, y in prof.items():
        ax.plot(taus, y, label=name)
        ax.fill_between(taus, ci[name][0], ci[name][1], alpha=0.2)
    ax.set_xscale("log")
    ax.set_xlabel(f"tau (score = {reference} RMS / policy RMS)")
    ax.set_ylabel("fraction of runs x tasks with score > tau")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def expand_agents(paths: Sequence[str]) -> list[str]:
    """Agent folders; a ``pma-gym sweep`` folder (``trials/*/config.yml``) stands for its trials."""
    out = []
    for p in paths:
        trials = Path(p) / "trials"
        if not (Path(p) / "config.yml").is_file() and trials.is_dir():
            found = sorted(str(d) for d in trials.iterdir() if (d / "config.yml").is_file())
            if not found:
                raise FileNotFoundError(f"sweep folder {p!r} has no trained trial under trials/")
            out += found
        else:
            out.append(p)
    return out


def section(rows: Sequence[Mapping], agents: Sequence[str], out: Path | None = None) -> str:
    """The benchmark report's statistics section: empty unless some configuration among ``agents``
    has at least two seeds; over the thesis joint scenarios, against every baseline that ran."""
    groups = seed_groups(agents) if agents else {}
    if not groups:
        return ""
    from pma_gym.scenarios import HELD_OUT

    labels = {Path(a).name for a in agents}
    scen = list(dict.fromkeys(r["scenario"] for r in rows if r["plant"] == STATS_PLANT and r["scenario"]
                              not in HELD_OUT))
    present = list(dict.fromkeys(r["policy"] for r in rows))
    if REFERENCE not in present or not scen:
        return (f"\n## Statistics over training seeds\n\nNot computed: they need {REFERENCE!r} and thesis "
                "joint scenarios in the run.\n")
    try:
        _metrics()
    except ModuleNotFoundError as exc:
        return f"\n## Statistics over training seeds\n\nNot computed: {exc}\n"
    return "\n" + report(rows, groups, [p for p in present if p not in labels], scen, out=out)
