"""Fresh training missions and episode seeds for imitation, disjoint from the suite's.

The expert (:class:`baselines.oracle.HJBOracleAgent`) labels states in missions drawn here,
never in the suite's (``auv_gym/data/suite/waypoint-v1``). A pool is, per training tier,
``n`` random missions of the env's own generator (``random_mission_waypoints`` points from
the origin, steps ``U[random_mission_min_step, v_r)``) each with the current placement its
draw seed gives; the missions and placements are the same for every imitation seed, so the
oracle solves each leg once (its leg cache keeps them on disk) and every seed reuses it.
Episode seeds (start heading and noise) are per imitation seed, round and tier.

All seeds come from ``SeedSequence([ENTROPY, ...])`` and are checked against every
seed the suite uses (:func:`suite_seeds`), and every pool placement and mission against
the suite's (:func:`check_disjoint`): an overlap is a ``ValueError``, never silent.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from auv_gym.benchmark.rollout import PlacementTuple, placement_of
from auv_gym.benchmark.suite import SuiteLeg, SuiteMission, load_suite
from auv_gym.benchmark.tiers import check_tier, tier_config
from auv_gym.config import AUVConfig
from auv_gym.envs.vector import AUVWaypointVectorEnv

#: The entropy word every imitation seed derives from ("DAgger" in ASCII, truncated).
ENTROPY = 0x44416767


@dataclass(frozen=True)
class TierPool:
    """One training tier's missions (``(n_points, 2)`` each) and placements (``None``: calm)."""

    tier: str
    missions: tuple[np.ndarray, ...]
    placements: tuple[PlacementTuple | None, ...]
    draw_seeds: tuple[int, ...]


def _tag(text: str) -> int:
    return zlib.crc32(text.encode("utf-8"))


def derived_seeds(n: int, *words: int | str) -> list[int]:
    """``n`` uint32 seeds of ``SeedSequence([ENTROPY, *words])`` (strings by crc32)."""
    key = [ENTROPY] + [_tag(w) if isinstance(w, str) else int(w) for w in words]
    return [int(s) for s in np.random.SeedSequence(key).generate_state(n, np.uint32)]


def _suite_items() -> list[SuiteMission | SuiteLeg]:
    suite = load_suite()
    out: list[SuiteMission | SuiteLeg] = []
    for tier in suite.missions:
        out.extend(suite.missions[tier])
        out.extend(suite.legs[tier])
    return out


def suite_seeds() -> frozenset[int]:
    """Every episode seed of the suite (all tiers, missions and legs)."""
    out: set[int] = set()
    for it in _suite_items():
        out.update(int(s) for s in it.seeds)
    return frozenset(out)


def suite_placements() -> frozenset[PlacementTuple]:
    """Every current placement of the suite (all tiers, missions and legs)."""
    out: set[PlacementTuple] = set()
    for it in _suite_items():
        if it.placement is not None:
            out.add(it.placement)
    return frozenset(out)


def check_seeds(seeds: Sequence[int], what: str) -> list[int]:
    """``seeds`` as ints; a ``ValueError`` naming ``what`` if any is one of the suite's."""
    out = [int(s) for s in seeds]
    clash = sorted(set(out) & suite_seeds())
    if clash:
        raise ValueError(f"{what}: seeds {clash[:5]} are the suite's episode seeds")
    return out


def training_config(tier: str, **overrides: object) -> AUVConfig:
    """``tier``'s physics (:func:`auv_gym.benchmark.tiers.tier_config`) with ``overrides``."""
    return tier_config(check_tier(tier), **overrides)  # type: ignore[arg-type]


def draw_pool(config: AUVConfig, tier: str, n: int) -> TierPool:
    """``n`` fresh missions of ``config``'s random generator with their placements."""
    seeds = check_seeds(derived_seeds(n, "pool", tier), f"pool of {tier}")
    venv = AUVWaypointVectorEnv(num_envs=n, config=config)
    venv.reset(seed=seeds)
    missions = tuple(np.array(w, dtype=np.float64) for w in venv.waypoints)
    place = venv.current_placements
    placements = tuple(placement_of(place, i) for i in range(n))
    venv.close()
    pool = TierPool(tier, missions, placements, tuple(seeds))
    check_disjoint(pool)
    return pool


def check_disjoint(pool: TierPool) -> None:
    """A ``ValueError`` if a pool mission or placement is one of the suite's."""
    clash = set(p for p in pool.placements if p is not None) & suite_placements()
    if clash:
        raise ValueError(f"pool of {pool.tier}: placements {sorted(clash)} are the suite's")
    suite_points = [it.waypoints for it in _suite_items()]
    for m in pool.missions:
        for w in suite_points:
            if m.shape == w.shape and np.allclose(m, w):
                raise ValueError(f"pool of {pool.tier}: a mission is the suite's")
    check_seeds(pool.draw_seeds, f"pool of {pool.tier}")
