"""Everything a report states, computed once: :func:`summarize` gives a :class:`Summary`.

Per (agent, setting, scope): :class:`~baselines.evaluation.stats.GroupStats`; the paired
differences agent - reference (:class:`~baselines.evaluation.stats.PairedStats`); and,
when the oracle was evaluated, each agent's normalised score
(:class:`~baselines.evaluation.score.NormalisedScore`). Scopes are ``"all"``,
``"group:<kind>"`` per mission kind, and each mission (an agent restricted to some
missions gets only the scopes it covers).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT, Setting
from baselines.evaluation.records import Evaluation, Keyed, PlacementTuple, RunKey
from baselines.evaluation.score import SCORE_METHOD, NormalisedScore, normalised_scores
from baselines.evaluation.stats import (
    CONFIDENCE,
    GroupStats,
    PairedStats,
    group_and_paired_stats,
    mission_groups,
)

#: What ``mission_cost`` and the score rest on (recorded in ``summary.json``).
COST_BASIS = (
    "mission_cost: eq. 9 summed over the legs for a completed mission (every waypoint "
    "reached); (1 + epsilon) * T_max + boundary_penalty for a failed one (lost or time "
    "limit), T_max the mission's time limit. cost: the paper's eq.-9 cost (-return)."
)


@dataclass
class Summary(Keyed):
    """Everything :func:`summarize` computes; :meth:`to_dict` is ``summary.json``'s layout.

    ``current_placements[setting][mission]``: the mission's fixed current placement
    (with ``fixed_current``; episode 0's otherwise). ``agent_missions``: the agents that
    ran only some missions, with those missions; ``agent_settings`` likewise the settings;
    ``diagnostics[RunKey(agent, setting)]``: agents' own counters (the oracle's fallbacks).
    """

    confidence: float
    reference: str | None
    episodes_per_mission: int
    seed: int
    agents: list[str]
    settings: list[Setting]
    missions: dict[str, np.ndarray]
    mission_kinds: dict[str, str]
    mission_groups: dict[str, list[str]]
    base_config: Any
    groups: list[GroupStats]
    paired: list[PairedStats]
    wall_time_s: dict[RunKey, float]
    run: dict[str, Any] | None = None
    oracle: str | None = None
    scores: list[NormalisedScore] = field(default_factory=list)
    fixed_current: bool = False
    current_placements: dict[str, dict[str, PlacementTuple | None]] = field(default_factory=dict)
    agent_missions: dict[str, list[str]] = field(default_factory=dict)
    agent_settings: dict[str, list[str]] = field(default_factory=dict)
    diagnostics: dict[RunKey, dict[str, int]] = field(default_factory=dict)
    #: ``"all"``, then ``"group:<kind>"`` per group, then each mission's name.
    scopes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "confidence": self.confidence,
            "reference": self.reference,
            "episodes_per_mission": self.episodes_per_mission,
            "seed": self.seed,
            "agents": list(self.agents),
            "settings": [asdict(s) for s in self.settings],
            "missions": {k: np.asarray(v).tolist() for k, v in self.missions.items()},
            "mission_groups": {k: list(v) for k, v in self.mission_groups.items()},
            "mission_kinds": dict(self.mission_kinds),
            "base_config": self.base_config.to_dict(),
            "groups": [g.to_dict() for g in self.groups],
            "paired": [p.to_dict() for p in self.paired],
            "wall_time_s": {str(k): v for k, v in self.wall_time_s.items()},
            "fixed_current": self.fixed_current,
            "current_placements": {
                s: {m: None if p is None else list(p) for m, p in by.items()}
                for s, by in self.current_placements.items()
            },
            "agent_missions": {k: list(v) for k, v in self.agent_missions.items()},
            "agent_settings": {k: list(v) for k, v in self.agent_settings.items()},
            "cost_basis": COST_BASIS,
            "diagnostics": {str(k): dict(v) for k, v in self.diagnostics.items()},
        }
        if self.oracle is not None:
            out["oracle"] = self.oracle
            out["score_method"] = SCORE_METHOD
            out["scores"] = [s.to_dict() for s in self.scores]
        if self.run is not None:
            out["run"] = dict(self.run)
        return out


def summarize(
    ev: Evaluation, reference: str = REFERENCE_AGENT, oracle: str = ORACLE_AGENT
) -> Summary:
    """Aggregates per (agent, setting) over every scope, the paired differences
    ``agent - reference`` of the per-episode cost (and time) for each, and the normalised
    scores (``reference`` the blind agent) when ``oracle`` was evaluated."""
    has_oracle = oracle in ev.agents and reference in ev.agents
    scores = normalised_scores(ev, reference, oracle) if has_oracle else []
    groups, paired = group_and_paired_stats(ev, reference)
    kinds = {m: ev.mission_kinds.get(m, "") for m in ev.missions}
    by_kind = mission_groups(kinds)
    placements: dict[str, dict[str, PlacementTuple | None]] = {}
    for (setting, mission), p in ev.placements.items():
        placements.setdefault(setting, {})[mission] = p
    return Summary(
        confidence=CONFIDENCE, reference=reference if reference in ev.agents else None,
        episodes_per_mission=ev.n_episodes, seed=ev.seed, agents=list(ev.agents),
        settings=list(ev.settings), missions=dict(ev.missions), mission_kinds=kinds,
        mission_groups=by_kind, base_config=ev.base_config, groups=groups,
        paired=paired, wall_time_s={k: round(v, 3) for k, v in ev.wall_time.items()},
        oracle=oracle if has_oracle else None,
        scores=scores,
        fixed_current=ev.fixed_current, current_placements=placements,
        agent_missions={k: list(v) for k, v in ev.agent_missions.items()},
        agent_settings={k: list(v) for k, v in ev.agent_settings.items()},
        diagnostics={k: dict(v) for k, v in ev.diagnostics.items()},
        scopes=["all", *(f"group:{k}" for k in by_kind), *ev.missions],
    )  # fmt: skip
