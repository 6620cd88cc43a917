"""Score a policy on the informative suite ``informative-v2``: :func:`evaluate_informative`
(reached through :func:`auv_gym.benchmark.evaluate` with ``tier="informative"``, or a budget
tier ``"informative-short"`` / ``"informative-long"``).

The score is D4RL's normalisation of the delivered information, paired per episode with
the shipped references on the suite's fixed episodes (common noise)::

    a, p, s = per-episode delivered information of the policy, of the paper's decoupled
              method (score 0) and of the tier's strongest baseline (score 1)
    score = stratified mean (a - p) / stratified mean (s - p)   (strata: the missions)

with the ratio estimator's 95 % delta-method interval
(:func:`auv_gym.benchmark.stats.ratio_ci`). Beside it, the information as a fraction of
the certified per-episode upper bound (docs/MODEL.md §6), stratified mean with its
Student-t interval (:func:`~auv_gym.benchmark.stats.stratified_halfwidth`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_gym.benchmark.informative_suite import (
    INFORMATIVE_VERSION,
    check_informative_tier,
    load_informative_references,
    load_informative_suite,
    run_mission,
)
from auv_gym.benchmark.policies import (
    TORCH_THREADS,
    PolicyPredictor,
    TierResult,
    check_policy,
    check_torch_threads,
    limit_torch_threads,
    progress_printer,
)
from auv_gym.benchmark.stats import ratio_ci, stratified_halfwidth
from auv_gym.validation import check_int

#: Observation fields of :class:`~auv_gym.envs.informative_config.InformativeConfig` a
#: policy may set (``obs_config``).
INFORMATIVE_OBS_FIELDS = ("obs_type", "patch_size", "patch_spacing", "map_size", "map_block")
#: How the intervals are computed.
INFORMATIVE_CI_METHOD = (
    "95 % delta method of the paired ratio (Welch-Satterthwaite t over the missions) vs the "
    "shipped per-episode references; fraction of the bound: stratified Student-t"
)


@dataclass(frozen=True)
class InformativeResult(TierResult):
    """What :func:`evaluate_informative` measured on one informative tier.

    ``score``, ``ci``: 0 = the paper's decoupled method, 1 = ``strongest``; ``information``
    (mean delivered information, mean over missions), ``information_ci``,
    ``fraction_of_bound`` and its ``fraction_ci``, ``bound`` (mean certified bound),
    ``paper_information``, ``strongest_information`` (the references on the same
    episodes), ``reached_rate``, ``episodes`` (per mission) and one row per mission.
    """

    tier: str
    suite_version: str
    score: float
    ci: tuple[float, float]
    information: float
    information_ci: tuple[float, float]
    fraction_of_bound: float
    fraction_ci: tuple[float, float]
    bound: float
    paper_information: float
    strongest: str
    strongest_information: float
    reached_rate: float
    episodes: int
    missions: tuple[dict[str, Any], ...]
    ci_method: str
    references_sha256: str
    wall_time_s: float

    def _summary_parts(self) -> tuple[str, ...]:
        """``summary_line()``: ``"<tier>: score S [lo, hi], information I (F % of bound),
        reached R %"``."""
        return (
            f"information {self.information:.3f} ({100 * self.fraction_of_bound:.1f} % of bound)",
            f"reached {100 * self.reached_rate:.1f} %",
        )


def _check_obs_config(obs_config: Mapping[str, Any] | None) -> dict[str, Any]:
    out = dict(obs_config or {})
    bad = [k for k in out if k not in INFORMATIVE_OBS_FIELDS]
    if bad:
        raise ValueError(
            f"obs_config may set only the informative observation fields "
            f"{list(INFORMATIVE_OBS_FIELDS)}; got {bad}"
        )
    return out


def _interval(groups: Sequence[np.ndarray]) -> tuple[float, tuple[float, float]]:
    m = stratified_halfwidth(groups)
    return m.mean, (m.mean - m.half_width, m.mean + m.half_width)


def paired_score(
    agent: Sequence[np.ndarray], paper: Sequence[np.ndarray], strongest: Sequence[np.ndarray]
) -> tuple[float, tuple[float, float]]:
    """The module docstring's score and interval of per-mission paired arrays."""
    num = [np.asarray(a) - np.asarray(p) for a, p in zip(agent, paper, strict=True)]
    den = [np.asarray(s) - np.asarray(p) for s, p in zip(strongest, paper, strict=True)]
    if float(np.mean([d.mean() for d in den])) <= 0.0:
        raise ValueError("the strongest reference does not beat the paper's method here")
    score, half = ratio_ci(num, den)
    return score, (score - half, score + half)


def evaluate_informative(
    policy: Any,
    tier: str = "informative",
    episodes: int | None = None,
    seed: int | None = None,
    progress: Any = None,
    *,
    obs_config: Mapping[str, Any] | None = None,
    torch_threads: int | None = TORCH_THREADS,
) -> InformativeResult:
    """Score ``policy`` on one informative tier (the module docstring).

    ``policy`` as for :func:`auv_gym.benchmark.evaluate`: a callable on a batch of
    observations (the flat ``Box``, or with ``obs_config={"obs_type": "dict"}`` the
    ``Dict``) returning ``(n,)`` or ``(n, 1)`` actions, or an SB3-style ``predict``.
    ``episodes``: ``None`` = all (32 per mission), ``k`` = the first ``k`` of each,
    paired with the references' first ``k``. ``seed``, ``torch_threads``: as for the
    waypoint tiers.
    """
    t0 = time.perf_counter()
    tier = check_informative_tier(tier)
    threads = check_torch_threads(torch_threads)
    fields = _check_obs_config(obs_config)
    deterministic = check_policy(policy, seed)
    tiers, _ = load_informative_suite()
    t = tiers[tier]
    k = len(t.seeds) if episodes is None else check_int("episodes", episodes, 1, len(t.seeds))
    refs = load_informative_references(tier)
    cfg = t.config.replace(**fields) if fields else t.config
    say = progress_printer(progress)
    got, rows = [], []
    for m in t.missions:
        with limit_torch_threads(threads):
            rec = run_mission(_act(PolicyPredictor(policy, deterministic)), cfg, m, t.seeds[:k])
        say(f"{tier}: {m.name} ({k} episodes): {time.perf_counter() - t0:.1f} s")
        got.append(rec)
    names = [m.name for m in t.missions]
    a = [r["delivered"] for r in got]
    p = [refs.delivered["paper"][n][:k] for n in names]
    s = [refs.delivered[refs.strongest][n][:k] for n in names]
    b = [refs.bound[n][:k] for n in names]
    for n, r, pp, ss, bb in zip(names, got, p, s, b, strict=True):
        rows.append(_row(n, r, pp, ss, bb))
    score, ci = paired_score(a, p, s)
    info, info_ci = _interval(a)
    frac, frac_ci = _interval([x / y for x, y in zip(a, b, strict=True)])
    return InformativeResult(
        tier=tier, suite_version=INFORMATIVE_VERSION, score=score, ci=ci, information=info,
        information_ci=info_ci, fraction_of_bound=frac, fraction_ci=frac_ci,
        bound=_mean(b), paper_information=_mean(p), strongest=refs.strongest,
        strongest_information=_mean(s),
        reached_rate=float(np.mean(np.concatenate([r["reached"] for r in got]))),
        episodes=k, missions=tuple(rows), ci_method=INFORMATIVE_CI_METHOD,
        references_sha256=refs.sha256, wall_time_s=round(time.perf_counter() - t0, 2),
    )  # fmt: skip


def _act(predictor: PolicyPredictor) -> Any:
    def act(_env: Any, obs: Any) -> np.ndarray:
        return predictor.predict(obs)[0]

    return act


def _mean(xs: Sequence[np.ndarray]) -> float:
    return float(np.mean([np.mean(x) for x in xs]))


def _row(
    name: str, rec: dict[str, Any], p: np.ndarray, s: np.ndarray, b: np.ndarray
) -> dict[str, Any]:
    d = rec["delivered"]
    try:
        score, ci = paired_score([d], [p], [s])
    except ValueError:
        score, ci = float("nan"), (float("nan"), float("nan"))
    reasons, counts = np.unique(rec["reason"].astype(str), return_counts=True)
    return {
        "name": name, "episodes": int(d.size), "information": float(d.mean()),
        "paper_information": float(p.mean()), "strongest_information": float(s.mean()),
        "bound": float(b.mean()), "fraction_of_bound": float(np.mean(d / b)),
        "score": score, "ci": ci, "reached_rate": float(rec["reached"].mean()),
        "reasons": {str(r): int(c) for r, c in zip(reasons, counts, strict=True)},
    }  # fmt: skip


def informative_normalized_score(tier: str, information: float) -> float:
    """``(information - P) / (S - P)`` with the shipped means of the paper's method ``P``
    and the strongest baseline ``S`` over the whole tier (mean over missions)."""
    refs = load_informative_references(check_informative_tier(tier))
    p = _mean(list(refs.delivered["paper"].values()))
    s = _mean(list(refs.delivered[refs.strongest].values()))
    return (float(information) - p) / (s - p)
