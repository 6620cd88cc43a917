"""rliable-style aggregates (Agarwal et al. 2021): the interquartile mean and stratified
bootstrap percentile intervals, over fixed strata (missions) of i.i.d. episodes.

``iqm`` is rliable's ``aggregate_iqm``: the 25 %-trimmed mean of all the scores pooled
(``scipy.stats.trim_mean(x, 0.25)``). :func:`stratified_bootstrap` resamples the episodes
of every stratum with replacement, separately (the strata stay fixed, as rliable's
``StratifiedBootstrap`` keeps its tasks), and returns the statistic's 2.5 / 97.5 %
percentiles over the replicates. Every draw comes from an explicit ``seed``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from auv_gym.benchmark.stats import CONFIDENCE, check_confidence
from auv_gym.validation import check_int

#: Replicates of the bootstrap (rliable's default is 2000 for tables).
REPS = 2000
#: The largest number of replicates (their arrays are held at once).
MAX_REPS = 100_000

Groups = Sequence[Sequence[float] | np.ndarray]


def iqm(x: Sequence[float] | np.ndarray) -> float:
    """The interquartile mean: the mean of the middle 50 % (``trim_mean(x, 0.25)``)."""
    from scipy.stats import trim_mean

    a = np.asarray(x, dtype=np.float64).ravel()
    if a.size == 0:
        raise ValueError("iqm needs at least one value")
    return float(trim_mean(a, 0.25))


def stratified_mean(groups: Groups) -> float:
    """The mean over strata of the stratum means."""
    return float(np.mean([np.mean(g) for g in groups]))


def pooled_iqm(groups: Groups) -> float:
    """:func:`iqm` of every stratum's values pooled."""
    return iqm(np.concatenate([np.asarray(g, dtype=np.float64).ravel() for g in groups]))


class BootstrapCI(NamedTuple):
    """A point estimate with its bootstrap percentile interval."""

    value: float
    low: float
    high: float


def stratified_bootstrap(
    groups: Groups,
    statistic: Callable[[Groups], float],
    *,
    seed: int,
    reps: int = REPS,
    confidence: float = CONFIDENCE,
) -> BootstrapCI:
    """``statistic(groups)`` with its stratified-bootstrap percentile interval.

    Each replicate redraws every stratum's episodes with replacement (the same count),
    from one ``np.random.default_rng(seed)``. A stratum may be ``(episodes, k)``: its rows
    are redrawn whole, so paired values (several agents on common noise) stay paired.
    """
    confidence = check_confidence(confidence)
    reps = check_int("reps", reps, 1, MAX_REPS)
    arrs = [np.asarray(g, dtype=np.float64) for g in groups]
    if not arrs or any(a.ndim == 0 or a.shape[0] == 0 for a in arrs):
        raise ValueError("groups must hold at least one non-empty stratum")
    rng = np.random.default_rng(seed)
    picks = [rng.integers(0, a.shape[0], (reps, a.shape[0])) for a in arrs]
    values = np.array([statistic([a[p[r]] for a, p in zip(arrs, picks, strict=True)])
                       for r in range(reps)])  # fmt: skip
    tail = 50.0 * (1.0 - confidence)
    lo, hi = np.percentile(values, [tail, 100.0 - tail])
    return BootstrapCI(float(statistic(arrs)), float(lo), float(hi))
