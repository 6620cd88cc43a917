"""Aggregates with confidence intervals, as typed results, and the scopes they cover.

:func:`mean_ci` (Student t), :func:`stratified_mean_ci` (the mean of mission means,
Welch-Satterthwaite t), :func:`wilson_ci` (a proportion); :func:`group_and_paired_stats`
gives every (agent, setting, scope)'s :class:`GroupStats` and its :class:`PairedStats`
against the reference from the episode records alone; scopes: docs/MODEL.md §7.6.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy import stats as scipy_stats

from auv_gym.benchmark.stats import CONFIDENCE, mean_halfwidth, stratified_halfwidth
from baselines.evaluation.missions import RANDOM, SA_PLANNED, UNSPECIFIED, is_cut_kind
from baselines.evaluation.records import EpisodeRecord, Evaluation, Keyed


@dataclass(frozen=True)
class Interval(Keyed):
    """A mean with its two-sided interval ``[ci_low, ci_high] = mean -+ half_width``."""

    mean: float
    ci_low: float
    ci_high: float
    half_width: float
    std: float
    n: int

    @classmethod
    def of(cls, mean: float, half: float, std: float, n: int) -> Interval:
        return cls(mean, mean - half, mean + half, half, std, int(n))

    def relative_to(self, ref_mean: float) -> RelativeInterval:
        """This interval, also divided by ``ref_mean`` (NaN where ``ref_mean`` is 0)."""

        def rel(v: float) -> float:
            return v / ref_mean if ref_mean else math.nan

        return RelativeInterval(
            self.mean, self.ci_low, self.ci_high, self.half_width, self.std, self.n,
            relative=rel(self.mean), relative_ci_low=rel(self.ci_low),
            relative_ci_high=rel(self.ci_high),
        )  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class RelativeInterval(Interval):
    """An :class:`Interval` of a difference, also relative to the reference's mean."""

    relative: float = math.nan
    relative_ci_low: float = math.nan
    relative_ci_high: float = math.nan


@dataclass(frozen=True)
class Rate(Keyed):
    """A proportion ``k / n`` with its Wilson interval."""

    rate: float
    ci_low: float
    ci_high: float
    k: int
    n: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def mean_ci(x: Sequence[float] | np.ndarray, confidence: float = CONFIDENCE) -> Interval:
    """Mean with a Student-t interval (:func:`auv_gym.benchmark.stats.mean_halfwidth`).

    ``n = 1`` gives an infinite half-width (no spread to estimate); ``n = 0`` NaN.
    """
    return Interval.of(*mean_halfwidth(x, confidence))


def stratified_mean_ci(
    groups: Sequence[Sequence[float] | np.ndarray], confidence: float = CONFIDENCE
) -> Interval:
    """Mean over strata of the stratum means with a Welch-Satterthwaite Student-t interval
    (:func:`auv_gym.benchmark.stats.stratified_halfwidth`, which says how)."""
    return Interval.of(*stratified_halfwidth(groups, confidence))


def wilson_ci(k: int, n: int, confidence: float = CONFIDENCE) -> Rate:
    """Proportion ``k/n`` with the Wilson score interval."""
    if n == 0:
        return Rate(math.nan, math.nan, math.nan, 0, 0)
    z = float(scipy_stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return Rate(p, max(0.0, centre - half), min(1.0, centre + half), int(k), int(n))


#: Episode metrics averaged (with :func:`stratified_mean_ci`) and counted (:func:`wilson_ci`).
MEAN_METRICS = ("mission_cost", "cost", "mission_time", "cost_time", "cost_control", "cost_boundary",
                "waypoints_reached")  # fmt: skip
RATE_METRICS = ("reached_all", "lost", "truncated")


@dataclass(frozen=True)
class GroupStats(Keyed):
    """One (agent, setting, scope)'s aggregates over its ``n`` episodes.

    ``mission_cost``: the benchmark's cost (a failed mission charged its failure cost,
    :func:`~baselines.evaluation.records.mission_cost`); ``cost``: the paper's eq.-9 cost.
    """

    agent: str
    setting: str
    mission: str
    n: int
    mission_cost: Interval
    cost: Interval
    mission_time: Interval
    cost_time: Interval
    cost_control: Interval
    cost_boundary: Interval
    waypoints_reached: Interval
    reached_all: Rate
    lost: Rate
    truncated: Rate

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"agent": self.agent, "setting": self.setting,
                               "mission": self.mission, "n": self.n}  # fmt: skip
        for key in (*MEAN_METRICS, *RATE_METRICS):
            out[key] = getattr(self, key).to_dict()
        return out


@dataclass(frozen=True)
class PairedStats(Keyed):
    """Paired differences ``agent - reference`` per episode of ``mission_cost``, ``cost``
    (eq. 9) and ``mission_time``.

    ``cost``: the stratified mean over the scope's missions of the per-mission mean
    differences with its Welch-Satterthwaite t interval ("on these missions").
    ``cost_across_missions`` (only with two or more missions, else ``None``): the same mean
    with the Student t interval over the ``M`` per-mission mean differences, ``M - 1``
    degrees of freedom ("on missions like these"). Both also relative to the reference's
    (stratified) mean; likewise for ``mission_time``.
    """

    agent: str
    reference: str
    setting: str
    mission: str
    cost: RelativeInterval
    mission_time: RelativeInterval
    mission_cost: RelativeInterval | None = None
    cost_across_missions: RelativeInterval | None = None
    mission_time_across_missions: RelativeInterval | None = None
    mission_cost_across_missions: RelativeInterval | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"agent": self.agent, "reference": self.reference,
                               "setting": self.setting, "mission": self.mission}  # fmt: skip
        for key in PAIRED_METRICS:
            if getattr(self, key) is None:
                continue
            out[key] = getattr(self, key).to_dict()
            across = getattr(self, f"{key}_across_missions")
            if across is not None:
                out[f"{key}_across_missions"] = across.to_dict()
        return out


#: The per-episode metrics :class:`PairedStats` differences.
PAIRED_METRICS = ("mission_cost", "cost", "mission_time")

_Index = Mapping[tuple[str, str, str, int], EpisodeRecord]


def group_stats(
    agent: str, setting: str, scope: str, recs: Sequence[EpisodeRecord], missions: Sequence[str]
) -> GroupStats:
    """The aggregates of ``recs`` (one agent and setting) over ``missions`` (the strata)."""

    def mean(key: str) -> Interval:
        return stratified_mean_ci([[getattr(r, key) for r in recs if r.mission == m]
                                   for m in missions])  # fmt: skip

    def rate(key: str) -> Rate:
        return wilson_ci(sum(bool(getattr(r, key)) for r in recs), len(recs))

    return GroupStats(
        agent, setting, scope, len(recs), mission_cost=mean("mission_cost"), cost=mean("cost"), mission_time=mean("mission_time"),
        cost_time=mean("cost_time"), cost_control=mean("cost_control"),
        cost_boundary=mean("cost_boundary"), waypoints_reached=mean("waypoints_reached"),
        reached_all=rate("reached_all"), lost=rate("lost"), truncated=rate("truncated"),
    )  # fmt: skip


def paired_stats(
    index: _Index, agent: str, reference: str, setting: str, scope: str,
    missions: Sequence[str], episodes: int,
) -> PairedStats:  # fmt: skip
    """:class:`PairedStats` of ``agent`` against ``reference`` over ``missions``."""
    found: dict[str, RelativeInterval | None] = {}
    for key in PAIRED_METRICS:
        diffs, refs = [], []
        for m in missions:
            ref = [getattr(index[(reference, setting, m, e)], key) for e in range(episodes)]
            own = [getattr(index[(agent, setting, m, e)], key) for e in range(episodes)]
            diffs.append([a - b for a, b in zip(own, ref, strict=True)])
            refs.append(ref)
        ref_mean = stratified_mean_ci(refs).mean
        found[key] = stratified_mean_ci(diffs).relative_to(ref_mean)
        if len(missions) > 1:
            between = mean_ci([float(np.mean(d)) for d in diffs])
            found[f"{key}_across_missions"] = between.relative_to(ref_mean)
    return PairedStats(agent, reference, setting, scope, **found)  # type: ignore[arg-type]


def mission_groups(kinds: Mapping[str, str] | Sequence[str]) -> dict[str, list[str]]:
    """Mission names grouped by kind, ``{kind: [names]}`` in order of first appearance.

    ``kinds`` maps each mission's name to its kind. Missions of no kind, and a group that
    would hold every mission, are left out. (Given a plain sequence of names, as reports
    written before kinds were recorded did, ``sa_*`` names count as SA-planned and
    ``random_*`` as random: the naming of ``auv-gym plan`` and :func:`~baselines.evaluation.missions.random_missions`.)
    """
    if not isinstance(kinds, Mapping):
        kinds = {m: _legacy_kind(m) for m in kinds}
    groups: dict[str, list[str]] = {}
    for name, kind in kinds.items():
        if kind != UNSPECIFIED:
            groups.setdefault(kind, []).append(name)
    return {k: v for k, v in groups.items() if len(v) < len(kinds)}


def _legacy_kind(name: str) -> str:
    if name.startswith("sa_"):
        return SA_PLANNED
    return RANDOM if name.startswith("random_") else UNSPECIFIED


def scope_missions(ev: Evaluation) -> dict[str, list[str]]:
    """Each scope's missions: ``"all"``, ``"group:<kind>"`` per mission group, each mission.

    ``"all"`` leaves out the missions cut to their first legs
    (:func:`~baselines.evaluation.missions.is_cut_kind`), which repeat legs of full
    missions, unless every mission is such a cut.
    """
    missions = list(ev.missions)
    kinds = {m: ev.mission_kinds.get(m, "") for m in missions}
    full = [m for m in missions if not is_cut_kind(kinds[m])]
    scopes: dict[str, list[str]] = {"all": full or missions}
    scopes.update({f"group:{k}": v for k, v in mission_groups(kinds).items()})
    scopes.update({m: [m] for m in missions})
    return scopes


def episode_index(ev: Evaluation) -> dict[tuple[str, str, str, int], EpisodeRecord]:
    """The episodes by ``(agent, setting, mission, episode)``."""
    return {(r.agent, r.setting, r.mission, r.episode): r for r in ev.episodes}


def missions_run(ev: Evaluation) -> dict[tuple[str, str], list[str]]:
    """The missions each ``(agent, setting name)`` has episodes of, in evaluation order."""
    ran: dict[tuple[str, str], set[str]] = {}
    for r in ev.episodes:
        ran.setdefault((r.agent, r.setting), set()).add(r.mission)
    return {key: [m for m in ev.missions if m in ms] for key, ms in ran.items()}


def group_and_paired_stats(
    ev: Evaluation, reference: str
) -> tuple[list[GroupStats], list[PairedStats]]:
    """Every (agent, setting, scope)'s :class:`GroupStats` and, beside ``reference``, its
    :class:`PairedStats`, for the scopes whose missions the agent (and the reference) ran."""
    scopes = scope_missions(ev)
    index = episode_index(ev)
    ran = {key: set(ms) for key, ms in missions_run(ev).items()}
    groups: list[GroupStats] = []
    paired: list[PairedStats] = []
    for s in ev.settings:
        ref = ran.get((reference, s.name))
        for a in ev.agents:
            own = ran.get((a, s.name))
            if own is None:
                continue
            for scope, ms in scopes.items():
                chosen = set(ms)
                if not chosen <= own:
                    continue  # an agent restricted to some missions: only scopes it covers
                recs = [r for r in ev.episodes
                        if r.agent == a and r.setting == s.name and r.mission in chosen]  # fmt: skip
                groups.append(group_stats(a, s.name, scope, recs, ms))
                if a != reference and ref is not None and chosen <= ref:
                    paired.append(
                        paired_stats(index, a, reference, s.name, scope, ms, ev.n_episodes)
                    )
    return groups, paired
