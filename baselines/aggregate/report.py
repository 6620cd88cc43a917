"""Files of an aggregate: Markdown, CSV, JSON and PNG, each written atomically.

In the output folder:

- ``aggregate.md``: per setting, a table of the median, IQM, mean and optimality gap
  with their intervals, and the probability of improvement over the blind agent;
- ``aggregate.csv``: the same numbers, one row per (setting, agent, metric);
- ``profiles.csv``: the performance profiles, one row per (setting, agent, tau);
- ``aggregate_scores.csv``: the per-(seed, mission) score table they were computed from;
- ``per_seed.csv``: per (setting, agent, seed) the mean normalised score over the
  setting's missions (those the aggregate used) and the mean mission cost over them
  (blank unless every one of those missions has a cost), ``best_seed`` marking the
  agent's seed of highest mean score (agents with several seeds); also a section of
  ``aggregate.md``;
- ``aggregate.json``: the parameters (rliable version, bootstrap reps, seed, blind
  agent), the missions used and left out per setting, and the skipped settings;
- per setting ``<setting>_intervals.png``, ``<setting>_profiles.png``,
  ``<setting>_improvement.png`` (rliable's ``plot_utils``).

Existing files are replaced only with ``force``; the files are written into a staging
folder and swapped in once complete (:func:`auv_gym.files.replace_dir`), so a failed write
leaves the earlier aggregate as it was.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.files import replace_dir
from auv_gym.io import write_atomic, write_json_atomic, write_text_atomic
from baselines.aggregate import _rliable
from baselines.aggregate.compute import METRICS, Aggregate, Estimate, SettingAggregate
from baselines.aggregate.table import ScoreTable

#: ``aggregate.csv``'s columns.
ESTIMATE_COLUMNS = tuple(f.name for f in fields(Estimate))
#: ``profiles.csv``'s columns.
PROFILE_COLUMNS = ("setting", "agent", "tau", "fraction", "ci_low", "ci_high")
FILES = ("aggregate.md", "aggregate.csv", "profiles.csv", "aggregate_scores.csv", "aggregate.json",
         "per_seed.csv")  # fmt: skip
#: ``per_seed.csv``'s columns.
PER_SEED_COLUMNS = ("setting", "agent", "seed", "n_missions", "mean_score", "mean_mission_cost",
                    "best_seed")  # fmt: skip
PLOTS = ("intervals", "profiles", "improvement")


def _stem(setting: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "_", setting)


def plot_paths(out: Path, setting: str) -> dict[str, Path]:
    return {k: out / f"{_stem(setting)}_{k}.png" for k in PLOTS}


def _fmt(e: Estimate) -> str:
    if not math.isfinite(e.estimate):
        return "n/a"
    if e.n_runs < 2:  # one run: nothing for the bootstrap to resample
        return f"{e.estimate:.3f}"
    return f"{e.estimate:.3f} [{e.ci_low:.3f}, {e.ci_high:.3f}]"


@dataclass(frozen=True)
class SeedRow:
    """One row of ``per_seed.csv``: ``mean_score = (1/M) sum_m X[seed, m]`` over the
    setting's ``M`` aggregated missions; ``mean_mission_cost`` likewise (NaN: a cost
    missing)."""

    setting: str
    agent: str
    seed: int
    n_missions: int
    mean_score: float
    mean_mission_cost: float
    best_seed: bool


def per_seed_rows(result: Aggregate, table: ScoreTable) -> list[SeedRow]:
    """Every (setting, agent, seed) of ``result``'s settings, over each setting's missions."""
    rows = []
    for s in result.settings:
        for a in s.agents:
            x = table.matrix(s.setting, a, s.missions)  # (n_seeds, n_missions)
            seeds = table.seeds(s.setting, a)
            means = x.mean(axis=1)
            best = int(np.argmax(means)) if len(seeds) > 1 else -1
            for i, seed in enumerate(seeds):
                costs = [table.costs.get((s.setting, a, seed, m), math.nan) for m in s.missions]
                rows.append(SeedRow(s.setting, a, seed, len(s.missions), float(means[i]),
                                    float(np.mean(costs)), i == best))  # fmt: skip
    return rows


def per_seed_csv(rows: list[SeedRow]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(PER_SEED_COLUMNS)
    for r in rows:
        w.writerow([r.setting, r.agent, r.seed, r.n_missions, repr(r.mean_score),
                    repr(r.mean_mission_cost) if math.isfinite(r.mean_mission_cost) else "",
                    r.best_seed])  # fmt: skip
    return buf.getvalue()


def per_seed_markdown(rows: list[SeedRow]) -> list[str]:
    """The per-seed section of ``aggregate.md``: a table per setting."""
    lines = ["## Per seed", "",
             "Mean over the setting's missions (those of its table above) of each run's "
             "normalised score and mission cost; * the agent's seed of highest mean score.",
             ""]  # fmt: skip
    for setting in dict.fromkeys(r.setting for r in rows):
        mine = [r for r in rows if r.setting == setting]
        lines += [f"### Setting `{setting}` ({mine[0].n_missions} missions)", "",
                  "| agent | seed | mean score | mean mission cost |", "|---|---|---|---|"]  # fmt: skip
        for r in mine:
            cost = f"{r.mean_mission_cost:.3f}" if math.isfinite(r.mean_mission_cost) else "—"
            star = " *" if r.best_seed else ""
            lines.append(f"| {r.agent} | {r.seed}{star} | {r.mean_score:.3f} | {cost} |")
        lines.append("")
    return lines


def markdown(result: Aggregate, table: ScoreTable | None = None) -> str:
    """``aggregate.md``: a table per setting; with ``table``, the per-seed section too."""
    p = result.params
    conf = int(round(100 * p["confidence"]))
    lines = [
        "# Aggregate normalised scores (rliable)",
        "",
        f"Normalised score: 0 = `{p['blind']}` (blind HJB), 1 = `{p['oracle']}`. Over runs "
        f"(training seeds) x missions; [{conf} % interval]: stratified bootstrap (runs "
        f"resampled within missions), percentile method, {p['reps']} resamples, seed "
        f"{p['seed']}; rliable {p['rliable']}. IQM: mean of the middle 50 % of all scores; "
        f"optimality gap: 1 - mean(min(score, 1)); P(X > {p['blind']}): probability that a "
        "run of X beats the blind agent on a mission, averaged over missions.",
        "",
    ]
    for s in result.settings:
        lines += _setting_table(s, p["blind"], conf)
    for name, why in result.skipped.items():
        lines += [f"## Setting `{name}`", "", f"Skipped: {why}.", ""]
    if table is not None and result.settings:
        lines += per_seed_markdown(per_seed_rows(result, table))
    return "\n".join(lines)


def _setting_table(s: SettingAggregate, blind: str, conf: int) -> list[str]:
    by = {(e.agent, e.metric): e for e in s.estimates + s.improvement}
    head = ["agent", "runs", "median", "IQM", "mean", "optimality gap", f"P(X > {blind})"]
    lines = [f"## Setting `{s.setting}`", "",
             f"{len(s.missions)} missions" + (f"; left out (a score not available): "
             f"{', '.join(f'`{m}`' for m in s.excluded)}" if s.excluded else "") + ".", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]  # fmt: skip
    for a in s.agents:
        cells = [_fmt(by[(a, m)]) for m in METRICS]
        poi = by.get((a, "probability_of_improvement"))
        n = by[(a, "iqm")].n_runs
        lines.append(f"| {a} | {n} | " + " | ".join(cells) + f" | {_fmt(poi) if poi else '—'} |")
    return [*lines, ""]


def estimates_csv(result: Aggregate) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(ESTIMATE_COLUMNS)
    for s in result.settings:
        for e in s.estimates + s.improvement:
            w.writerow([repr(v) if isinstance(v, float) else v for v in asdict(e).values()])
    return buf.getvalue()


def profiles_csv(result: Aggregate) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(PROFILE_COLUMNS)
    for s in result.settings:
        for a, (frac, lo, hi) in s.profiles.items():
            for k, tau in enumerate(s.taus):
                w.writerow([s.setting, a, repr(float(tau)), repr(float(frac[k])),
                            repr(float(lo[k])), repr(float(hi[k]))])  # fmt: skip
    return buf.getvalue()


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return write_atomic(path, lambda fh: fh.write(buf.getvalue()))


def plot_setting(s: SettingAggregate, out: Path, blind: str) -> dict[str, Path]:
    """The three PNGs of one setting (rliable's plot_utils)."""
    import matplotlib.pyplot as plt

    _, _, plot_utils = _rliable.load()
    paths = plot_paths(out, s.setting)
    by = {(e.agent, e.metric): e for e in s.estimates}
    names = ["Median", "IQM", "Mean", "Optimality gap"]
    points = {a: [by[(a, m)].estimate for m in METRICS] for a in s.agents}
    cis = {a: [[by[(a, m)].ci_low for m in METRICS], [by[(a, m)].ci_high for m in METRICS]]
           for a in s.agents}  # fmt: skip
    fig, _ = plot_utils.plot_interval_estimates(
        points, {a: _arr(c) for a, c in cis.items()}, names, algorithms=s.agents,
        max_ticks=3, subfigure_width=4.0, xlabel=f"{s.setting}: normalised score",
        xlabel_y_coordinate=-0.25, wspace=0.25,
    )  # fmt: skip
    _save(fig, paths["intervals"])
    fig, ax = plt.subplots(figsize=(7, 4))
    plot_utils.plot_performance_profiles(
        {a: v[0] for a, v in s.profiles.items()}, s.taus,
        performance_profile_cis={a: (v[1], v[2]) for a, v in s.profiles.items()}, ax=ax,
        xlabel=r"normalised score $\tau$", ylabel=r"fraction of runs with score $> \tau$",
    )  # fmt: skip
    ax.legend(handles=ax.get_lines(), loc="best", fontsize="small")
    ax.set_title(s.setting)
    _save(fig, paths["profiles"])
    fig, ax = plt.subplots(figsize=(5, 0.6 + 0.5 * max(1, len(s.improvement))))
    pairs = {f"{e.agent},{blind}": [e.estimate] for e in s.improvement}
    ints = {f"{e.agent},{blind}": _arr([[e.ci_low], [e.ci_high]]) for e in s.improvement}
    if pairs:
        plot_utils.plot_probability_of_improvement(
            pairs, ints, ax=ax, xticks=[0.0, 0.25, 0.5, 0.75, 1.0]
        )
    ax.set_xlim(-0.02, 1.02)
    ax.set_title(f"{s.setting}: P(X > {blind})")
    _save(fig, paths["improvement"])
    return paths


def _arr(x: Any) -> Any:
    import numpy as np

    return np.asarray(x, dtype=np.float64)


def write_aggregate(
    result: Aggregate,
    table: ScoreTable,
    out: str | Path,
    *,
    force: bool = False,
    plots: bool = True,
) -> dict[str, Path]:
    """Write the files of the module docstring to ``out``; returns them by name.

    A ``ValueError`` names the first file that exists already unless ``force``.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out: {out} exists and is not a folder")
    targets = [out / f for f in FILES]
    if plots:
        targets += [p for s in result.settings for p in plot_paths(out, s.setting).values()]
    existing = [p for p in targets if p.exists()]
    if existing and not force:
        raise ValueError(f"out: {existing[0]} exists; pass force (--force) to replace it")
    seeds = per_seed_rows(result, table)  # before anything is written: it checks the table
    info = {**result.params, "skipped": dict(result.skipped), "settings": {
        s.setting: {"agents": s.agents, "missions": s.missions, "excluded": s.excluded}
        for s in result.settings}}  # fmt: skip

    def build(stage: Path) -> dict[str, Path]:
        paths = {
            "scores": write_text_atomic(stage / "aggregate_scores.csv", table.to_csv()),
            "per_seed": write_text_atomic(stage / "per_seed.csv", per_seed_csv(seeds)),
            "csv": write_text_atomic(stage / "aggregate.csv", estimates_csv(result)),
            "profiles": write_text_atomic(stage / "profiles.csv", profiles_csv(result)),
            "json": write_json_atomic(stage / "aggregate.json", info),
            "table": write_text_atomic(stage / "aggregate.md", markdown(result, table)),
        }
        if plots:
            for s in result.settings:
                for kind, path in plot_setting(s, stage, result.params["blind"]).items():
                    paths[f"{s.setting}_{kind}"] = path
        return paths

    # staged, then swapped in: a failed write leaves the folder's earlier aggregate whole
    staged = replace_dir(out, build, owned=is_aggregate_file)
    return {kind: out / path.name for kind, path in staged.items()}


def is_aggregate_file(name: str) -> bool:
    """Whether a file name in an output folder is one :func:`write_aggregate` writes."""
    return name in FILES or name.endswith(tuple(f"_{kind}.png" for kind in PLOTS))
