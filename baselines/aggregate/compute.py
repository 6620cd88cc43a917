"""Aggregate statistics of normalised scores over runs x missions, with rliable.

Per setting, each agent's scores form a matrix ``X`` of shape ``(n_runs, n_missions)``
(runs: training seeds). rliable computes

- ``median``, ``iqm``, ``mean``, ``optimality_gap``: the median of the per-mission mean
  scores, the interquartile mean of all ``n_runs * n_missions`` scores (the 25 %
  trimmed mean: the mean of the scores between the pooled 25th and 75th percentiles),
  their mean, and ``1 - mean(min(X, 1))`` (the shortfall from the oracle);
- performance profiles ``P(tau)``: the fraction of the ``n_runs * n_missions`` scores
  above ``tau``;
- the probability of improvement over the blind agent ``Y``:
  ``P(X > Y) = (1/M) sum_m P(X_m > Y_m)``, ``P(X_m > Y_m)`` the Mann-Whitney ``U`` of
  mission ``m``'s runs divided by ``n_x n_y`` (ties count one half);

each with a stratified bootstrap interval (percentile method): runs are resampled with
replacement within each mission, the missions fixed. Randomness: one explicit
``np.random.Generator`` (or a seed) yields the seed of each bootstrap, in a fixed order
(per setting: the aggregates, the profiles, then each agent's probability of
improvement), so a result is reproducible from the seed
(:func:`baselines.aggregate._rliable.seeded`).

A mission on which any agent's score is NaN (not available) is left out of that
setting (listed in ``excluded``); a setting with no mission left is skipped.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.aggregate import _rliable
from baselines.aggregate.table import ScoreTable
from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT

#: The aggregate metrics, in rliable's order of presentation.
METRICS = ("median", "iqm", "mean", "optimality_gap")
#: Metric name of the probability of improvement over the blind agent.
POI = "probability_of_improvement"


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its stratified bootstrap interval (a CSV row)."""

    setting: str
    agent: str
    metric: str
    estimate: float
    ci_low: float
    ci_high: float
    n_runs: int
    n_missions: int
    versus: str = ""


@dataclass
class SettingAggregate:
    """One setting's results: ``profiles[agent] = (P(tau), low, high)``, each ``(T,)``."""

    setting: str
    agents: list[str]
    missions: list[str]
    excluded: list[str]
    estimates: list[Estimate]
    taus: np.ndarray
    profiles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]
    improvement: list[Estimate]


@dataclass
class Aggregate:
    """:func:`aggregate`'s result: per setting, and the parameters (``aggregate.json``)."""

    settings: list[SettingAggregate]
    params: dict[str, Any] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)


def _rng(rng: np.random.Generator | int) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)) or rng < 0:
        raise ValueError(f"rng must be a np.random.Generator or an integer seed >= 0; got {rng!r}")
    return np.random.default_rng(int(rng))


def _draw_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, 2**32, dtype=np.uint64))


def aggregate_metrics(x: np.ndarray) -> np.ndarray:
    """``[median, iqm, mean, optimality_gap]`` of a ``(n_runs, n_missions)`` matrix (rliable)."""
    _, metrics, _ = _rliable.load()
    return np.array([metrics.aggregate_median(x), metrics.aggregate_iqm(x),
                     metrics.aggregate_mean(x), metrics.aggregate_optimality_gap(x)])  # fmt: skip


def interval_estimates(
    scores: dict[str, Any],
    func: Callable[..., np.ndarray],
    seed: int,
    reps: int,
    confidence: float,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """rliable's ``get_interval_estimates`` (stratified bootstrap, percentile) under
    ``seed``: ``(points[key] (K,), intervals[key] (2, K))``."""
    library, _, _ = _rliable.load()
    with _rliable.seeded(seed):
        return library.get_interval_estimates(
            scores, func, reps=reps, confidence_interval_size=confidence
        )


def performance_profiles(
    scores: dict[str, np.ndarray], taus: np.ndarray, seed: int, reps: int, confidence: float
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """rliable's score-distribution profiles under ``seed``: ``agent -> (P, low, high)``."""
    library, _, _ = _rliable.load()
    with _rliable.seeded(seed):
        prof, cis = library.create_performance_profile(
            scores, taus, reps=reps, confidence_interval_size=confidence
        )
    return {k: (np.asarray(prof[k]), np.asarray(cis[k][0]), np.asarray(cis[k][1])) for k in prof}


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """rliable's ``P(X > Y)`` of two ``(n_runs, n_missions)`` matrices (module docstring)."""
    _, metrics, _ = _rliable.load()
    return float(metrics.probability_of_improvement(x, y))


def pairwise_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``[P(X > Y)]`` by counting pairs: per mission ``m``,
    ``mean_{i,j} ([x_im > y_jm] + [x_im = y_jm] / 2)``, then the mean over missions.

    The same number as :func:`probability_of_improvement` (``U / (n_x n_y)``, ties one
    half), vectorised: inside the bootstrap it replaces scipy's per-mission Mann-Whitney
    call, which costs about a millisecond each.
    """
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return np.array([float(np.mean(gt + 0.5 * eq))])


def default_taus(values: np.ndarray, n: int = 101) -> np.ndarray:
    """``n`` thresholds from ``min(0, min score)`` to ``max(1, max score)``."""
    lo = min(0.0, float(np.min(values))) if values.size else 0.0
    hi = max(1.0, float(np.max(values))) if values.size else 1.0
    return np.linspace(lo, hi, n)


#: Most bootstrap resamples (``reps``, ``profile_reps``): rliable keeps every resample's
#: estimates (``reps x 101`` floats per agent for a profile), so 1e11 asked for 73 TiB.
MAX_REPS = 1_000_000


def _check(reps: int, profile_reps: int, confidence: float) -> None:
    for name, v in (("reps", reps), ("profile_reps", profile_reps)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 10 <= v <= MAX_REPS:
            raise ValueError(f"{name} must be an integer in [10, {MAX_REPS}]; got {v!r}")
    if not (isinstance(confidence, float) and 0.5 <= confidence < 1.0):
        raise ValueError(f"confidence must be a float in [0.5, 1); got {confidence!r}")


def _matrices(
    table: ScoreTable, setting: str
) -> tuple[dict[str, np.ndarray], list[str], list[str]]:
    agents = table.agents(setting)
    missions = table.missions(setting)
    raw = {a: table.matrix(setting, a, missions) for a in agents}
    ok = [j for j in range(len(missions)) if all(np.isfinite(x[:, j]).all() for x in raw.values())]
    excluded = [m for j, m in enumerate(missions) if j not in ok]
    return {a: x[:, ok] for a, x in raw.items()}, [missions[j] for j in ok], excluded


def aggregate_setting(
    table: ScoreTable,
    setting: str,
    rng: np.random.Generator,
    *,
    blind: str = REFERENCE_AGENT,
    reps: int = 10_000,
    profile_reps: int = 2_000,
    confidence: float = 0.95,
    taus: Sequence[float] | None = None,
) -> SettingAggregate | str:
    """One setting's :class:`SettingAggregate`, or why it is skipped (a sentence)."""
    if blind not in table.agents(setting):
        raise ValueError(
            f"setting {setting!r}: no scores of the blind agent {blind!r} (agents: "
            f"{table.agents(setting)}); it is the reference of the probability of improvement"
        )
    scores, missions, excluded = _matrices(table, setting)
    if not missions:
        return f"no mission with every agent's score available (excluded: {excluded})"
    agents = list(scores)
    points, cis = interval_estimates(scores, aggregate_metrics, _draw_seed(rng), reps, confidence)
    estimates = [
        Estimate(
            setting,
            a,
            name,
            float(points[a][k]),
            float(cis[a][0][k]),
            float(cis[a][1][k]),
            scores[a].shape[0],
            len(missions),
        )  # fmt: skip
        for a in agents
        for k, name in enumerate(METRICS)
    ]
    grid = default_taus(np.concatenate([x.ravel() for x in scores.values()])) if taus is None \
        else np.asarray(taus, dtype=np.float64)  # fmt: skip
    profiles = performance_profiles(scores, grid, _draw_seed(rng), profile_reps, confidence)
    improvement = []
    for a in agents:
        if a == blind:
            continue
        pair = [scores[a], scores[blind]]
        p, ci = interval_estimates({a: pair}, pairwise_improvement, _draw_seed(rng), reps,
                                   confidence)  # fmt: skip
        point = probability_of_improvement(*pair)
        if not math.isclose(point, float(p[a][0]), abs_tol=1e-12):
            raise RuntimeError(f"pair count {p[a][0]} != rliable's P(X > Y) {point}")
        improvement.append(Estimate(setting, a, POI, point, float(ci[a][0][0]),
                                    float(ci[a][1][0]), scores[a].shape[0], len(missions),
                                    versus=blind))  # fmt: skip
    return SettingAggregate(setting, agents, missions, excluded, estimates, grid, profiles,
                            improvement)  # fmt: skip


def aggregate(
    table: ScoreTable,
    rng: np.random.Generator | int = 0,
    *,
    blind: str = REFERENCE_AGENT,
    oracle: str = ORACLE_AGENT,
    reps: int = 10_000,
    profile_reps: int = 2_000,
    confidence: float = 0.95,
    settings: Sequence[str] | None = None,
) -> Aggregate:
    """Every setting's aggregates, profiles and probabilities of improvement over ``blind``
    (module docstring); ``rng`` seeds every bootstrap. ``oracle`` is only recorded."""
    _check(reps, profile_reps, confidence)
    gen = _rng(rng)
    chosen = table.settings() if settings is None else list(settings)
    unknown = [s for s in chosen if s not in table.settings()]
    if unknown:
        raise ValueError(f"settings: {unknown} not in the table (it has {table.settings()})")
    out = Aggregate([], {
        "rliable": _rliable.version(), "method": "stratified bootstrap, percentile",
        "reps": int(reps), "profile_reps": int(profile_reps), "confidence": confidence,
        "seed": None if isinstance(rng, np.random.Generator) else int(rng),
        "blind": blind, "oracle": oracle,
    })  # fmt: skip
    for s in chosen:
        res = aggregate_setting(table, s, gen, blind=blind, reps=reps,
                                profile_reps=profile_reps, confidence=confidence)  # fmt: skip
        if isinstance(res, str):
            out.skipped[s] = res
        else:
            out.settings.append(res)
    return out


def is_degenerate(e: Estimate) -> bool:
    """One run only: the stratified bootstrap has nothing to resample."""
    return e.n_runs < 2 or not math.isfinite(e.ci_low)
