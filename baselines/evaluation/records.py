"""The harness's result types: one episode's metrics, a batch's arrays, a whole evaluation.

Every result of the evaluation package is a dataclass read by attribute. For code written
against the earlier dict results, :class:`Keyed` adds read-only access by field name
(``stat["mean"]``); ``in`` is false for a field that holds ``None``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from auv_gym.benchmark.costs import failure_cost, mission_cost
from auv_gym.benchmark.rollout import PlacementTuple

if TYPE_CHECKING:
    from auv_gym.config import AUVConfig
    from baselines.evaluation.agents import Setting


class RunKey(NamedTuple):
    """One (agent, setting) run of an evaluation; ``str`` is the reports' ``"<agent>/<setting>"``."""

    agent: str
    setting: str

    def __str__(self) -> str:
        return f"{self.agent}/{self.setting}"

    @classmethod
    def parse(cls, text: str) -> RunKey:
        """The key written as ``"<agent>/<setting>"`` (setting names hold no ``/``)."""
        agent, _, setting = str(text).rpartition("/")
        return cls(agent, setting)


class TrackKey(NamedTuple):
    """The (agent, setting, mission) of an episode-0 trajectory."""

    agent: str
    setting: str
    mission: str


class Keyed:
    """Read-only mapping access to a dataclass's fields (``obj["name"]``, ``"name" in obj``)."""

    def __getitem__(self, key: str) -> Any:
        if key not in self:
            raise KeyError(key)
        return getattr(self, key)

    def __contains__(self, key: object) -> bool:
        names = {f.name for f in fields(self)}  # type: ignore[arg-type]
        return key in names and getattr(self, str(key)) is not None

    def keys(self) -> Iterator[str]:
        return (f.name for f in fields(self) if getattr(self, f.name) is not None)  # type: ignore[arg-type]

    def get(self, key: str, default: Any = None) -> Any:
        return self[key] if key in self else default


@dataclass
class EpisodeRecord(Keyed):
    """One episode's metrics (a CSV row).

    ``cost = cost_time + cost_control + cost_boundary`` (eq. 9 summed over the legs plus
    eq. 23's penalty when lost: the paper's cost, the env's ``-return``).
    ``mission_cost`` is the benchmark's cost (:func:`mission_cost`): ``cost`` when every
    waypoint was reached, else ``failure_cost`` (:func:`failure_cost`, which exceeds any
    completed mission's cost). ``leg_times[k]`` is the time of leg ``k`` (0 for a target
    inside the start ball, NaN if not reached). ``placement_field``, ``placement_shift_x``,
    ``placement_shift_y``, ``placement_symmetry``: the episode's current placement
    (:class:`auv_gym.currents.Placement`; ``None`` without currents).
    """

    agent: str
    setting: str
    mission: str
    episode: int
    seed: int
    n_targets: int
    mission_time: float
    cost: float
    cost_time: float
    cost_control: float
    cost_boundary: float
    waypoints_reached: int
    reached_all: bool
    lost: bool
    truncated: bool
    leg_times: list[float]
    placement_field: int | None = None
    placement_shift_x: float | None = None
    placement_shift_y: float | None = None
    placement_symmetry: int | None = None
    mission_cost: float | None = None
    failure_cost: float | None = None

    def __post_init__(self) -> None:
        if self.mission_cost is None and self.failure_cost is not None:
            self.mission_cost = mission_cost(self.cost, self.reached_all, self.failure_cost)

    @property
    def placement(self) -> PlacementTuple | None:
        """``(field, shift_x, shift_y, symmetry)``, or ``None`` without currents."""
        p = (self.placement_field, self.placement_shift_x, self.placement_shift_y,
             self.placement_symmetry)  # fmt: skip
        return None if any(v is None for v in p) else p  # type: ignore[return-value]


@dataclass
class Evaluation:
    """What :func:`baselines.evaluation.evaluate` measured.

    ``trajectories[(agent, setting, mission)]`` is episode 0's ``(T, 3)`` track (for the
    figures); ``placements[(setting, mission)]`` episode 0's current placement (with
    ``fixed_current``, every episode's); ``mission_kinds[mission]`` the mission's kind
    (:mod:`baselines.evaluation.missions`); ``agent_missions[agent]`` the missions an agent
    ran when not all of them (absent: all); ``agent_settings[agent]`` likewise the settings
    (names) an agent ran when not all of them. ``diagnostics[RunKey(agent, setting)]``: an
    agent's own counters (the oracle's ``fallback_steps`` and ``steps``), by :class:`RunKey`
    like ``wall_time``.
    """

    episodes: list[EpisodeRecord]
    agents: list[str]
    settings: list[Setting]
    missions: dict[str, np.ndarray]
    n_episodes: int
    seed: int
    base_config: AUVConfig
    trajectories: dict[TrackKey, np.ndarray]
    placements: dict[tuple[str, str], PlacementTuple | None]
    wall_time: dict[RunKey, float]
    mission_kinds: dict[str, str] = field(default_factory=dict)
    fixed_current: bool = False
    agent_missions: dict[str, list[str]] = field(default_factory=dict)
    agent_settings: dict[str, list[str]] = field(default_factory=dict)
    diagnostics: dict[RunKey, dict[str, int]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.complete_mission_costs()

    def complete_mission_costs(self) -> None:
        """Fill ``mission_cost`` and ``failure_cost`` of records that lack them (reports
        written before they were recorded), from each setting's config; done on creation."""
        configs = {s.name: s.config(self.base_config) for s in self.settings}
        for r in self.episodes:
            if r.mission_cost is None and r.setting in configs:
                r.failure_cost = failure_cost(configs[r.setting], r.n_targets + 1)
                r.mission_cost = mission_cost(r.cost, r.reached_all, r.failure_cost)

    def runs(self, agent: str, setting: str) -> bool:
        """Whether ``agent`` ran in the setting named ``setting``."""
        chosen = self.agent_settings.get(agent)
        return agent in self.agents and (chosen is None or setting in chosen)

    def missions_of(self, agent: str) -> list[str]:
        """The missions ``agent`` ran, in evaluation order."""
        chosen = self.agent_missions.get(agent)
        return list(self.missions) if chosen is None else [m for m in self.missions if m in chosen]
