"""The normalised score: how much of the gap between the blind HJB and the oracle an agent closes.

For one setting and a set of missions (strata ``m = 1..M``, episodes ``e`` on common
random numbers), with ``b``, ``o``, ``a`` the per-episode mission costs
(:func:`~baselines.evaluation.records.mission_cost`: eq. 9 for a completed mission, the
fixed failure charge ``(1 + eps) T_max + boundary_penalty`` for a lost or timed-out one) of the blind HJB agent
(the reference, :data:`~baselines.evaluation.agents.REFERENCE_AGENT`), the oracle and
the agent::

    n_me = b_me - a_me          (the agent's improvement on the blind agent)
    d_me = b_me - o_me          (the oracle's: the headroom)
    N = (1/M) sum_m mean_e n_me,   D = (1/M) sum_m mean_e d_me
    score = N / D               (0: the blind HJB, 1: the oracle; docs/MODEL.md)

The interval is the ratio estimator's delta method (linearisation): with the residuals
``z_me = n_me - score d_me``, ``Var(score) ~ Var(zbar) / D^2``, where ``zbar`` is the
stratified mean of ``z`` (per stratum ``Var(n) - 2 score Cov(n, d) + score^2 Var(d)``,
over ``n_m`` episodes), and the half-width is ``t_{(1+c)/2, df} se(zbar) / |D|`` with the
Welch-Satterthwaite ``df`` of the strata (:func:`~baselines.evaluation.stats.stratified_mean_ci`
applied to ``z``). The pairing on common noise enters through ``Cov(n, d)``. The score is
reported only where the headroom is clearly positive (the paired interval of ``D`` lies
above 0); elsewhere it is ``n/a`` (NaN), as the ratio is then unstable.

The oracle is the per-leg optimum: its value is 0 on entering the target's delta-ball,
blind to the next leg, so an agent that sees the next waypoint can cut corners and score
slightly above 1. Failures are charged, not their (small) eq.-9 cost, so that fleeing or
stalling until the time limit cannot score above an agent that completes the mission.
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
