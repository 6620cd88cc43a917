"""Means with Student-t intervals, stratified over missions, and the paired ratio's interval.

The numerical core of the benchmark's intervals, shared by :mod:`auv_gym.benchmark` and
``baselines.evaluation.stats`` / ``baselines.evaluation.score`` (which wrap these numbers
in their result types). Missions (or legs) are fixed strata, episodes within a stratum
are i.i.d.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from auv_gym.validation import check_range

#: Two-sided confidence level of every interval.
CONFIDENCE = 0.95


class MeanCI(NamedTuple):
    """A mean with the half-width of its two-sided interval, the pooled std and the count."""

    mean: float
    half_width: float
    std: float
    n: int


def check_confidence(confidence: float) -> float:
    """``confidence`` as a float in the open interval ``(0, 1)``; a ``ValueError`` naming
    ``confidence`` and that range otherwise (outside it the quantile is NaN or infinite)."""
    return check_range("confidence", confidence, 0, 1, lo_open=True, hi_open=True)


def t_quantile(confidence: float, df: float) -> float:
    """Student t's ``(1 + confidence) / 2`` quantile with ``df`` degrees of freedom."""
    from scipy import stats

    return float(stats.t.ppf(0.5 + check_confidence(confidence) / 2, df))


def mean_halfwidth(x: Sequence[float] | np.ndarray, confidence: float = CONFIDENCE) -> MeanCI:
    """Mean with a Student-t interval: ``mean +- t_{(1+c)/2, n-1} s / sqrt(n)``.

    ``n = 1`` gives an infinite half-width (no spread to estimate); ``n = 0`` NaN.
    """
    confidence = check_confidence(confidence)
    a = np.asarray(x, dtype=np.float64)
    n = a.size
    if n == 0:
        return MeanCI(math.nan, math.nan, math.nan, 0)
    if n == 1:
        return MeanCI(float(a.mean()), math.inf, math.nan, 1)
    std = float(a.std(ddof=1))
    return MeanCI(float(a.mean()), t_quantile(confidence, n - 1) * std / math.sqrt(n), std, n)


def stratified_halfwidth(
    groups: Sequence[Sequence[float] | np.ndarray], confidence: float = CONFIDENCE
) -> MeanCI:
    """Mean over strata of the stratum means, ``(1/M) sum_m mean_m``, with a Student-t interval.

    ``se^2 = (1/M^2) sum_m v_m`` with ``v_m = s_m^2 / n_m``: missions are fixed strata (not
    a random sample of missions), episodes within a mission are i.i.d. The half-width is
    ``t_{(1+c)/2, df} se`` with the Welch-Satterthwaite degrees of freedom
    ``df = (sum_m v_m)^2 / sum_m (v_m^2 / (n_m - 1))`` (Satterthwaite 1946; Welch 1947):
    with few episodes per mission the normal ``z`` would undercover (about 81 % instead of
    95 % at ``n_m = 2``). With one stratum this is :func:`mean_halfwidth`. All strata with
    zero variance give a zero half-width; a stratum with one episode an infinite one.
    """
    confidence = check_confidence(confidence)
    arrs = [np.asarray(g, dtype=np.float64) for g in groups if len(g)]
    if len(arrs) <= 1:
        return mean_halfwidth(arrs[0] if arrs else [], confidence)
    m = len(arrs)
    mean = float(np.mean([a.mean() for a in arrs]))
    if any(a.size < 2 for a in arrs):
        half = math.inf
    else:
        v = np.array([a.var(ddof=1) / a.size for a in arrs])
        dof = np.array([a.size - 1 for a in arrs], dtype=np.float64)
        total = float(v.sum())
        if total == 0.0:
            half = 0.0
        else:
            df = total**2 / float(np.sum(v**2 / dof))
            half = t_quantile(confidence, df) * math.sqrt(total) / m
    n = int(sum(a.size for a in arrs))
    std = float(np.concatenate(arrs).std(ddof=1)) if n > 1 else math.nan
    return MeanCI(mean, half, std, n)


def ratio_ci(
    numer: Sequence[Sequence[float] | np.ndarray],
    denom: Sequence[Sequence[float] | np.ndarray],
    confidence: float = CONFIDENCE,
) -> tuple[float, float]:
    """``(N / D, half-width)`` of the paired ratio of stratified means (delta method).

    ``numer[m]`` and ``denom[m]`` hold stratum ``m``'s per-episode values, paired;
    ``N``, ``D`` are their stratified means. With the residuals ``z = n - (N/D) d``,
    ``Var(N/D) ~ Var(zbar) / D^2`` (the ratio estimator's linearisation), so the half-width
    is :func:`stratified_halfwidth` of ``z`` over ``|D|``; the pairing enters through
    ``Cov(n, d)``. ``D = 0`` gives ``(nan, nan)``.
    """
    n = [np.asarray(x, dtype=np.float64) for x in numer]
    d = [np.asarray(x, dtype=np.float64) for x in denom]
    if len(n) != len(d) or any(a.shape != b.shape for a, b in zip(n, d, strict=True)):
        raise ValueError("numer and denom must hold paired arrays of the same shapes")
    big_n = float(np.mean([a.mean() for a in n]))
    big_d = float(np.mean([b.mean() for b in d]))
    if big_d == 0.0:
        return math.nan, math.nan
    r = big_n / big_d
    z = [a - r * b for a, b in zip(n, d, strict=True)]
    return r, stratified_halfwidth(z, confidence).half_width / abs(big_d)
