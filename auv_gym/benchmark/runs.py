"""Run a predictor on a tier's fixed missions or legs: the per-episode mission costs.

One function for everything the suite measures, the scored policy and the references
alike (:func:`auv_gym.benchmark.evaluate`; the references' rebuild in ``baselines.suite``),
so a policy's costs and the shipped ones are computed the same way, episode by episode on
the same seeds, current placements and (legs) start headings.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_gym.benchmark.costs import failure_cost, mission_cost
from auv_gym.benchmark.rollout import Predictor, run_batch
from auv_gym.benchmark.suite import Suite, SuiteLeg, SuiteMission
from auv_gym.benchmark.tiers import tier_config
from auv_gym.config import AUVConfig

Item = SuiteMission | SuiteLeg


@dataclass(frozen=True)
class ItemRun:
    """One mission's (or leg's) episodes: ``(episodes,)`` arrays."""

    name: str
    mission_cost: np.ndarray
    cost: np.ndarray
    reached_all: np.ndarray
    truncated: np.ndarray
    lost: np.ndarray
    time: np.ndarray


def track_items(
    suite: Suite, tier: str, track: str, names: Sequence[str] | None = None
) -> list[Item]:
    """The tier's missions (``track="mission"``) or legs (``"leg"``), all or those named."""
    items: Sequence[Item] = suite.missions[tier] if track == "mission" else suite.legs[tier]
    if names is None:
        return list(items)
    by = {it.name: it for it in items}
    unknown = [n for n in names if n not in by]
    if unknown:
        raise ValueError(f"unknown {track}s {unknown}; the tier has {list(by)}")
    return [by[n] for n in names]


def track_config(suite: Suite, tier: str, track: str, **overrides: Any) -> AUVConfig:
    """The config a track runs under: the tier's (with ``overrides``, e.g. ``obs_mode``),
    and for the legs ``max_time = suite.leg_max_time``."""
    extra = {"max_time": suite.leg_max_time} if track == "leg" else {}
    return tier_config(tier, **{**overrides, **extra})


def run_items(
    predictor: Predictor, config: AUVConfig, items: Sequence[Item], episodes: int
) -> list[ItemRun]:
    """The first ``episodes`` episodes of each of ``items`` as one vector-env batch.

    Each item's episodes use its seeds, its fixed current placement (when the config has
    currents) and, for a leg, its start heading. Mission costs follow
    :func:`~auv_gym.benchmark.costs.mission_cost` with the item's
    :func:`~auv_gym.benchmark.costs.failure_cost` under ``config``.
    """
    k = int(episodes)
    missions = [it.waypoints for it in items for _ in range(k)]
    seeds = [s for it in items for s in it.seeds[:k]]
    place = [it.placement for it in items for _ in range(k)]
    placements = None if config.current_model == "none" or None in place else place
    legs = [it for it in items if isinstance(it, SuiteLeg)]
    if legs and len(legs) != len(items):
        raise ValueError("one batch runs either missions or legs")
    headings = [it.heading for it in legs for _ in range(k)] if legs else None
    run = run_batch(predictor, config, missions, seeds, placements=placements,  # type: ignore[arg-type]
                    headings=headings)  # fmt: skip
    out, m = run.metrics, []
    for j, it in enumerate(items):
        rows = slice(j * k, (j + 1) * k)
        n_wp = len(it.waypoints)
        reached = out.reached[rows] == n_wp - 1
        cost = out.cost[rows]
        fail = failure_cost(config, n_wp)
        mc = np.array([mission_cost(c, r, fail) for c, r in zip(cost, reached, strict=True)])
        m.append(ItemRun(it.name, mc, cost.copy(), reached, out.truncated[rows].copy(),
                         out.lost[rows].copy(), out.time[rows].copy()))  # fmt: skip
    return m
