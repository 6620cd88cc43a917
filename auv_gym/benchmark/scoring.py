"""Score a policy on the suite: :func:`evaluate` and :func:`get_normalized_score`.

The score of a track (missions, or single legs) is D4RL's normalisation on the suite's
fixed episodes, paired per episode with the shipped references (:mod:`~auv_gym.benchmark.suite`)::

    b, o, a = per-episode mission costs of the blind HJB law, the oracle, the policy
    N = stratified mean of (b - a),  D = stratified mean of (b - o)   (strata: missions/legs)
    score = N / max(D, HEADROOM_FLOOR * C_b)            (0: the blind law, 1: the oracle)

``C_b`` is the blind law's mean cost. Where the oracle's headroom ``D`` is below
:data:`HEADROOM_FLOOR` of ``C_b`` (no currents, or ``sigma`` = 0.25, where the per-leg
optimum ties with the blind law) the denominator is that floor, so the score stays finite
and counts improvements in units of 1 % of the blind law's cost; the result says so
(``floored``). The interval (95 %) is the ratio estimator's delta method: with
``z = (b - a) - score (b - o)``, ``half = t se(zbar) / D`` over the strata's
Welch-Satterthwaite degrees of freedom (:func:`auv_gym.benchmark.stats.ratio_ci`), or,
with the floor, ``t se(N) / floor``. One episode per mission gives an infinite
half-width and a finite score; the score is never NaN.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, overload

import numpy as np

from auv_gym.benchmark.informative_scoring import (
    InformativeResult,
    evaluate_informative,
    informative_normalized_score,
)
from auv_gym.benchmark.informative_suite import (
    INFORMATIVE_TIER_IDS,
    INFORMATIVE_TIERS,
    INFORMATIVE_TRACKS,
    InformativeTierName,
)
from auv_gym.benchmark.policies import (
    TORCH_THREADS,
    PolicyPredictor,
    TierResult,
    check_policy,
    check_torch_threads,
    fmt_float,
    limit_torch_threads,
    progress_printer,
)
from auv_gym.benchmark.runs import ItemRun, run_items, track_config, track_items
from auv_gym.benchmark.stats import ratio_ci, stratified_halfwidth
from auv_gym.benchmark.suite import SUITE_VERSION, TRACKS, load_references, load_suite
from auv_gym.benchmark.tiers import WaypointTierName, check_tier
from auv_gym.config import OBS_MODES
from auv_gym.validation import check_choice, check_int, check_range

#: The smallest denominator of the score, as a fraction of the blind law's mean cost.
HEADROOM_FLOOR = 0.01
#: How the interval is computed.
CI_METHOD = (
    "95 % delta method of the paired ratio (Welch-Satterthwaite t over the missions or "
    "legs), vs the shipped per-episode references"
)
#: AUVConfig fields a policy's observation may set beside ``obs_mode``: names with these prefixes.
OBS_FIELD_PREFIXES = ("obs_", "patch")


@dataclass(frozen=True)
class TrackScore:
    """One track's score with its interval, denominator and whether it was floored."""

    score: float
    ci: tuple[float, float]
    denominator: float
    floored: bool


def track_score(
    blind: Sequence[np.ndarray], oracle: Sequence[np.ndarray], agent: Sequence[np.ndarray]
) -> TrackScore:
    """The normalised score of per-stratum paired costs (the module docstring's rule)."""
    imp = [np.asarray(b) - np.asarray(a) for b, a in zip(blind, agent, strict=True)]
    gap = [np.asarray(b) - np.asarray(o) for b, o in zip(blind, oracle, strict=True)]
    c_b = float(np.mean([np.mean(b) for b in blind]))
    d = float(np.mean([g.mean() for g in gap]))
    floor = HEADROOM_FLOOR * abs(c_b)
    if d >= floor and d > 0.0:
        score, half = ratio_ci(imp, gap)
        return TrackScore(score, (score - half, score + half), d, False)
    n = stratified_halfwidth(imp)
    score, half = n.mean / floor, n.half_width / floor
    return TrackScore(score, (score - half, score + half), floor, True)


@dataclass(frozen=True)
class BenchmarkResult(TierResult):
    """What :func:`evaluate` measured on one tier (``to_dict()`` gives JSON-able values).

    Mission track: ``score`` and ``ci`` (95 %), ``cost`` (mean mission cost: eq. 9 of a
    completed mission, the failure charge otherwise), ``reached_rate``,
    ``time_limit_rate``, ``lost_rate``, ``blind_cost``, ``oracle_cost`` (the shipped
    references' means on the same episodes) and ``missions`` (one row per mission).
    Leg track: ``leg_score``, ``leg_ci``, ``leg_cost``, ``leg_blind_cost``,
    ``leg_oracle_cost``, ``legs``. ``episodes``: episodes per mission and per leg;
    ``floored``: per track, whether the score's denominator is the headroom floor;
    ``max_episode_time``: per track, the policy's longest episode (the batch's length).
    """

    tier: str
    suite_version: str
    obs_mode: str
    score: float
    ci: tuple[float, float]
    cost: float
    reached_rate: float
    time_limit_rate: float
    lost_rate: float
    episodes: int
    missions: tuple[dict[str, Any], ...]
    leg_score: float
    leg_ci: tuple[float, float]
    leg_cost: float
    legs: tuple[dict[str, Any], ...]
    blind_cost: float
    oracle_cost: float
    leg_blind_cost: float
    leg_oracle_cost: float
    floored: dict[str, bool]
    max_episode_time: dict[str, float]
    ci_method: str
    references_sha256: str
    wall_time_s: float

    def _summary_parts(self) -> tuple[str, ...]:
        """``summary_line()``: ``"<tier>: score S [lo, hi], leg L [lo, hi], reached R %, cost C"``."""
        lo, hi = self.leg_ci
        return (
            f"leg {self.leg_score:.3f} [{fmt_float(lo)}, {fmt_float(hi)}]",
            f"reached {100 * self.reached_rate:.1f} %",
            f"cost {self.cost:.2f}",
        )


def _check_obs_config(obs_config: Mapping[str, Any] | None) -> dict[str, Any]:
    out = dict(obs_config or {})
    bad = [k for k in out if not str(k).startswith(OBS_FIELD_PREFIXES) or k == "obs_mode"]
    if bad:
        raise ValueError(
            f"obs_config may set only observation fields (names starting with "
            f"{OBS_FIELD_PREFIXES}, not obs_mode); got {bad}"
        )
    return out


def _rates(runs: Sequence[ItemRun]) -> tuple[float, float, float]:
    cat = {
        k: np.concatenate([getattr(r, k) for r in runs])
        for k in ("reached_all", "truncated", "lost")
    }
    return tuple(float(cat[k].mean()) for k in ("reached_all", "truncated", "lost"))  # type: ignore[return-value]


def _rows(runs: Sequence[ItemRun], b: Sequence[np.ndarray], o: Sequence[np.ndarray],
          kinds: Sequence[str]) -> tuple[dict[str, Any], ...]:  # fmt: skip
    rows = []
    for r, bb, oo, kind in zip(runs, b, o, kinds, strict=True):
        s = track_score([bb], [oo], [r.mission_cost])
        reached, limit, lost = _rates([r])
        rows.append({
            "name": r.name, "kind": kind, "episodes": int(r.mission_cost.size),
            "cost": float(r.mission_cost.mean()), "blind_cost": float(bb.mean()),
            "oracle_cost": float(oo.mean()), "score": s.score, "ci": s.ci,
            "reached_rate": reached, "time_limit_rate": limit, "lost_rate": lost,
        })  # fmt: skip
    return tuple(rows)


def _check_episodes(episodes: Any, most: int) -> int:
    if episodes is None:
        return most
    return check_int("episodes", episodes, 1, most)


@overload
def evaluate(
    policy: Any, tier: InformativeTierName, obs_mode: str = ..., episodes: int | None = ...,
    seed: int | None = ..., progress: Any = ..., *, obs_config: Mapping[str, Any] | None = ...,
    torch_threads: int | None = ...,
) -> InformativeResult: ...  # fmt: skip
@overload
def evaluate(
    policy: Any, tier: WaypointTierName = ..., obs_mode: str = ..., episodes: int | None = ...,
    seed: int | None = ..., progress: Any = ..., *, obs_config: Mapping[str, Any] | None = ...,
    torch_threads: int | None = ...,
) -> BenchmarkResult: ...  # fmt: skip
@overload
def evaluate(
    policy: Any, tier: str, obs_mode: str = ..., episodes: int | None = ...,
    seed: int | None = ..., progress: Any = ..., *, obs_config: Mapping[str, Any] | None = ...,
    torch_threads: int | None = ...,
) -> TierResult: ...  # fmt: skip
def evaluate(
    policy: Any,
    tier: str = "currents",
    obs_mode: str = "paper",
    episodes: int | None = None,
    seed: int | None = None,
    progress: Any = None,
    *,
    obs_config: Mapping[str, Any] | None = None,
    torch_threads: int | None = TORCH_THREADS,
) -> TierResult:
    """Score ``policy`` on one tier of the suite ``waypoint-v1`` (module docstring).

    An informative tier (``"informative"``, ``"informative-short"``, ``"informative-long"``
    or its id) is scored by :func:`auv_gym.benchmark.informative_scoring.evaluate_informative`
    instead, and returns its ``InformativeResult`` (score 0 = the paper's decoupled method,
    1 = the tier's strongest baseline, information as a fraction of the certified bound).
    Both results share :class:`~auv_gym.benchmark.policies.TierResult`; the overloads give
    a type checker the exact one for a literal tier name.

    ``policy``: a callable on a batch of observations ``(n, d) -> (n,)`` or ``(n, 1)``
    actions (a lambda works), or an object with SB3's ``predict``; anything else is a
    ``TypeError``. It runs on the native vector env with the tier's config and the
    observation ``obs_mode`` (one of ``"paper"``, ``"extended"``, ``"patch"``; further
    observation fields such as ``patch_size`` in ``obs_config``), on every mission and
    leg of the tier at once.

    ``episodes``: ``None`` runs every episode of the suite (32 per mission and per leg);
    ``k`` runs the first ``k`` of each (``1 <= k <= 32``), paired with the same first ``k``
    of the shipped references. ``k = 1`` gives an infinite interval, never NaN.

    ``seed``: ``None`` (default) queries the policy deterministically
    (``deterministic=True`` for SB3). The episodes' own draws (start headings, noise,
    current placements) are ALWAYS the suite's fixed seeds, whatever ``seed`` is, so the
    pairing with the references holds. An int seeds a stochastic SB3-style policy through
    its ``set_random_seed`` and samples its actions (``deterministic=False``); for a plain
    callable it is a ``ValueError`` (seed the callable's own Generator instead).

    ``progress``: a callable given one line per stage, or ``True`` for stderr.

    ``torch_threads``: torch's thread count while the policy runs, restored afterwards
    (default :data:`~auv_gym.benchmark.policies.TORCH_THREADS` = 1: an SB3 MLP is fastest
    on one, and far faster on a loaded machine); ``None`` leaves torch's setting. Without
    torch imported (a numpy policy) it does nothing; the benchmark never imports torch.
    """
    family = _FAMILIES[_family(tier)]
    options = family.check_options(obs_mode, obs_config)
    return family.evaluate(policy, tier, episodes, seed, progress,
                           torch_threads=torch_threads, **options)  # fmt: skip


def _evaluate_waypoint(
    policy: Any, tier: str, episodes: int | None, seed: int | None, progress: Any, *,
    obs_mode: str, obs_config: Mapping[str, Any], torch_threads: int | None = TORCH_THREADS,
) -> BenchmarkResult:  # fmt: skip
    """:func:`evaluate` on a waypoint tier (``obs_mode``, ``obs_config`` checked)."""
    t0 = time.perf_counter()
    tier = check_tier(tier)
    threads = check_torch_threads(torch_threads)
    obs_fields = dict(obs_config)
    deterministic = check_policy(policy, seed)
    suite = load_suite()
    k = _check_episodes(episodes, suite.mission_episodes)
    refs = load_references(tier)
    say = progress_printer(progress)
    out: dict[str, Any] = {}
    for track in TRACKS:
        items = track_items(suite, tier, track)
        cfg = track_config(suite, tier, track, obs_mode=obs_mode, **obs_fields)
        ke = min(k, suite.leg_episodes if track == "leg" else suite.mission_episodes)
        t1 = time.perf_counter()
        with limit_torch_threads(threads):
            runs = run_items(PolicyPredictor(policy, deterministic), cfg, items, ke)
        say(f"{tier}: {track}s ({len(items)} x {ke} episodes): {time.perf_counter() - t1:.1f} s")
        names = [it.name for it in items]
        b, o = refs.of("blind", track, names, ke), refs.of("oracle", track, names, ke)
        kinds = [getattr(it, "kind", "leg") for it in items]
        out[track] = (runs, b, o, track_score(b, o, [r.mission_cost for r in runs]), kinds)
    return _result(tier, obs_mode, k, out, refs.sha256, time.perf_counter() - t0)


def is_informative(tier: Any) -> bool:
    """Whether ``tier`` names an informative tier (or its registered id)."""
    return isinstance(tier, str) and (
        tier in INFORMATIVE_TIERS or tier in INFORMATIVE_TIER_IDS.values()
    )


def _family(tier: Any) -> str:
    return "informative" if is_informative(tier) else "waypoint"


def _waypoint_options(obs_mode: str, obs_config: Mapping[str, Any] | None) -> dict[str, Any]:
    obs_mode = check_choice("obs_mode", obs_mode, OBS_MODES)
    return {"obs_mode": obs_mode, "obs_config": _check_obs_config(obs_config)}


def _informative_options(obs_mode: str, obs_config: Mapping[str, Any] | None) -> dict[str, Any]:
    if obs_mode != "paper":
        raise ValueError(
            f"obs_mode applies to the waypoint tiers; the informative tiers observe "
            f"InformativeConfig's layout (obs_config: obs_type, patch_size, ...); got {obs_mode!r}"
        )
    return {"obs_config": obs_config}  # evaluate_informative checks its fields


def _informative_score(tier: str, cost: float, track: str) -> float:
    """``cost`` is then the tier's mean delivered information; the informative tiers have
    the mission track only, so ``track`` must be ``"mission"``."""
    check_choice("track", track, INFORMATIVE_TRACKS)
    return informative_normalized_score(tier, check_range("cost", cost, 0, 1e300))


def _mean(xs: Sequence[np.ndarray]) -> float:
    return float(np.mean([np.mean(x) for x in xs]))


def _result(tier: str, obs_mode: str, k: int, out: dict[str, Any], sha: str,
            wall: float) -> BenchmarkResult:  # fmt: skip
    mr, mb, mo, ms, mk = out["mission"]
    lr, lb, lo, ls, lk = out["leg"]
    reached, limit, lost = _rates(mr)
    return BenchmarkResult(
        tier=tier, suite_version=SUITE_VERSION, obs_mode=obs_mode,
        score=ms.score, ci=ms.ci, cost=_mean([r.mission_cost for r in mr]),
        reached_rate=reached, time_limit_rate=limit, lost_rate=lost, episodes=k,
        missions=_rows(mr, mb, mo, mk), leg_score=ls.score, leg_ci=ls.ci,
        leg_cost=_mean([r.mission_cost for r in lr]), legs=_rows(lr, lb, lo, lk),
        blind_cost=_mean(mb), oracle_cost=_mean(mo), leg_blind_cost=_mean(lb),
        leg_oracle_cost=_mean(lo), floored={"mission": ms.floored, "leg": ls.floored},
        max_episode_time={"mission": max(float(r.time.max()) for r in mr),
                          "leg": max(float(r.time.max()) for r in lr)},
        ci_method=CI_METHOD, references_sha256=sha, wall_time_s=round(wall, 2),
    )  # fmt: skip


def get_normalized_score(tier: str, cost: float, track: str = "mission") -> float:
    """D4RL's map from a mean cost on the whole suite to its score, with the shipped
    references: ``(C_blind - cost) / max(C_blind - C_oracle, HEADROOM_FLOOR C_blind)``
    (0 at the blind law's mean, 1 at the oracle's where the headroom is not floored).

    ``track``: ``"mission"`` (mean mission cost) or ``"leg"`` (mean leg cost). ``cost``
    must be finite and ``>= 0``; one so large that the score overflows is refused too.

    On an informative tier ``cost`` is the tier's mean delivered information and the map
    is :func:`~auv_gym.benchmark.informative_scoring.informative_normalized_score`
    (0 = the paper's method, 1 = the strongest baseline); those tiers have no leg track,
    so ``track`` must be ``"mission"`` (anything else is a ``ValueError`` naming ``track``).
    """
    return _FAMILIES[_family(tier)].normalise(tier, cost, track)


def _waypoint_score(tier: str, cost: float, track: str) -> float:
    tier = check_tier(tier)
    track = check_choice("track", track, TRACKS)
    # a cost is a sum of (1 + eps u^2) dt > 0: a negative one would score above 1 silently
    c = check_range("cost", cost, 0, None)
    refs = load_references(tier)
    names = list(refs.costs["blind"][track])
    b = refs.of("blind", track, names, 10**9)
    o = refs.of("oracle", track, names, 10**9)
    c_b, c_o = _mean(b), _mean(o)
    score = (c_b - c) / max(c_b - c_o, HEADROOM_FLOOR * abs(c_b))
    if not math.isfinite(score):  # a finite cost near the float limit overflows to -inf
        raise ValueError(f"cost {c!r} is too large: its normalized score overflows to {score}")
    return score


@dataclass(frozen=True)
class _Family:
    """How :func:`evaluate` and :func:`get_normalized_score` treat one family of tiers:
    ``check_options(obs_mode, obs_config)`` gives ``evaluate``'s observation keywords,
    ``evaluate(policy, tier, episodes, seed, progress, **options)``,
    ``normalise(tier, cost, track)``."""

    check_options: Callable[[str, Mapping[str, Any] | None], dict[str, Any]]
    evaluate: Callable[..., Any]
    normalise: Callable[[str, float, str], float]


_FAMILIES = {
    "waypoint": _Family(_waypoint_options, _evaluate_waypoint, _waypoint_score),
    "informative": _Family(_informative_options, evaluate_informative, _informative_score),
}
