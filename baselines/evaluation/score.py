"""The normalised score: how much of the gap between the blind HJB and the oracle an agent closes.

``score = (C_blind - C_agent) / (C_blind - C_oracle)`` in mission cost, paired per episode
(0: the blind HJB, 1: the oracle, the per-leg optimum, so an agent that sees the next
waypoint may score slightly above 1), with the ratio estimator's delta-method interval;
reported only where the headroom is clearly positive (docs/MODEL.md §5 and §7.6).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from auv_gym.benchmark.stats import ratio_ci
from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT
from baselines.evaluation.records import Evaluation, Keyed
from baselines.evaluation.stats import (
    CONFIDENCE,
    Interval,
    Rate,
    missions_run,
    scope_missions,
    stratified_mean_ci,
    wilson_ci,
)

#: How the score's interval is computed (recorded in ``summary.json``).
SCORE_METHOD = "delta method (ratio estimator, Welch-Satterthwaite t over missions)"
#: Name of the scope holding exactly the missions a restricted oracle ran.
ORACLE_SCOPE = "oracle_missions"


@dataclass(frozen=True)
class NormalisedScore(Keyed):
    """One agent's normalised score in one setting over one scope's missions.

    ``mission_cost``: the agent's mean mission cost (the score's basis); ``cost``: its
    mean eq.-9 cost; ``improvement``: ``C_blind - C_agent`` and ``gap``:
    ``C_blind - C_oracle`` in mission cost, both paired per episode; ``score`` with
    ``[ci_low, ci_high]`` (NaN unless ``available``: ``gap.ci_low > 0``); ``reached_all``,
    ``truncated`` (the time limit) and ``lost``: the agent's rates over the scope.
    """

    agent: str
    blind: str
    oracle: str
    setting: str
    mission: str
    cost: Interval
    improvement: Interval
    gap: Interval
    score: float
    ci_low: float
    ci_high: float
    half_width: float
    available: bool
    mission_cost: Interval | None = None
    reached_all: Rate | None = None
    truncated: Rate | None = None
    lost: Rate | None = None

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def score_of(
    blind: Sequence[np.ndarray],
    oracle: Sequence[np.ndarray],
    agent: Sequence[np.ndarray],
    confidence: float = CONFIDENCE,
) -> tuple[Interval, Interval, float, float, bool]:
    """``(improvement, gap, score, half_width, available)`` from per-mission paired costs."""
    imp = [np.asarray(b) - np.asarray(a) for b, a in zip(blind, agent, strict=True)]
    gap = [np.asarray(b) - np.asarray(o) for b, o in zip(blind, oracle, strict=True)]
    gap_ci = stratified_mean_ci(gap, confidence)
    ok = bool(gap_ci.ci_low > 0.0)
    score, half = ratio_ci(imp, gap, confidence) if ok else (math.nan, math.nan)
    return stratified_mean_ci(imp, confidence), gap_ci, score, half, ok


def score_scopes(ev: Evaluation, oracle: str = ORACLE_AGENT) -> dict[str, list[str]]:
    """The scopes the score is reported for: those of :func:`scope_missions` whose missions
    the oracle all ran, and, if it ran only some, :data:`ORACLE_SCOPE` (exactly those)."""
    ran = _missions_of(missions_run(ev), ev, oracle)
    scopes = {k: v for k, v in scope_missions(ev).items() if set(v) <= set(ran)}
    if ran != list(ev.missions):
        scopes = {ORACLE_SCOPE: ran, **scopes}
    return scopes


def _missions_of(ran: dict[tuple[str, str], list[str]], ev: Evaluation, agent: str) -> list[str]:
    """The missions ``agent`` has episodes of in any setting, in evaluation order."""
    mine = {m for (a, _), ms in ran.items() if a == agent for m in ms}
    return [m for m in ev.missions if m in mine]


def normalised_scores(
    ev: Evaluation, blind: str = REFERENCE_AGENT, oracle: str = ORACLE_AGENT
) -> list[NormalisedScore]:
    """Every agent's :class:`NormalisedScore` per setting and score scope (empty unless
    both ``blind`` and ``oracle`` were evaluated; only in the settings both ran)."""
    if blind not in ev.agents or oracle not in ev.agents:
        return []
    index = {(r.agent, r.setting, r.mission, r.episode): r for r in ev.episodes}
    ran = missions_run(ev)

    def per_mission(
        agent: str, setting: str, ms: Sequence[str], key: str = "mission_cost"
    ) -> list[np.ndarray]:
        return [np.array([getattr(index[(agent, setting, m, e)], key)
                          for e in range(ev.n_episodes)], dtype=np.float64)
                for m in ms]  # fmt: skip

    def rate(agent: str, setting: str, ms: Sequence[str], key: str) -> Rate:
        flags = np.concatenate(per_mission(agent, setting, ms, key))
        return wilson_ci(int(flags.sum()), int(flags.size))

    out = []
    for s in ev.settings:
        if (blind, s.name) not in ran or (oracle, s.name) not in ran:
            continue
        for scope, ms in score_scopes(ev, oracle).items():
            b, o = per_mission(blind, s.name, ms), per_mission(oracle, s.name, ms)
            for a in ev.agents:
                if (a, s.name) not in ran or not set(ms) <= set(_missions_of(ran, ev, a)):
                    continue
                own = per_mission(a, s.name, ms)
                imp, gap, score, half, ok = score_of(b, o, own)
                out.append(NormalisedScore(
                    a, blind, oracle, s.name, scope,
                    stratified_mean_ci(per_mission(a, s.name, ms, "cost")), imp, gap,
                    score, score - half, score + half, half, ok,
                    mission_cost=stratified_mean_ci(own),
                    reached_all=rate(a, s.name, ms, "reached_all"),
                    truncated=rate(a, s.name, ms, "truncated"),
                    lost=rate(a, s.name, ms, "lost"),
                ))  # fmt: skip
    return out
