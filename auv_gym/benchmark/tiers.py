"""The benchmark's four tiers: each a set of :class:`~auv_gym.config.AUVConfig` overrides.

``calm`` (a) has no current; ``currents`` (b) the paper's GP gradient currents at RMS
0.4 v; ``noisy`` (c) the same currents with the stronger noise ``sigma`` = 0.25 (the
paper's Fig. 6c); ``strong`` (d) GP currents at RMS 0.8 v. Each tier is registered as a
Gymnasium id (:data:`TIER_IDS`) whose default config is :func:`tier_config`.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, Literal

from auv_gym.config import AUVConfig
from auv_gym.validation import check_choice

#: The tiers, in the order a (calm) .. d (strong).
TIERS: tuple[str, ...] = ("calm", "currents", "noisy", "strong")

#: Each tier's registered Gymnasium id.
TIER_IDS: MappingProxyType[str, str] = MappingProxyType({
    "calm": "AUVWaypoint-Calm-v0",
    "currents": "AUVWaypoint-Currents-v0",
    "noisy": "AUVWaypoint-Noisy-v0",
    "strong": "AUVWaypoint-Strong-v0",
})  # fmt: skip

#: Each tier's letter in the paper's Fig. 6 numbering (``d`` is the strong-current tier).
TIER_LETTERS: MappingProxyType[str, str] = MappingProxyType(
    {"calm": "a", "currents": "b", "noisy": "c", "strong": "d"}
)

#: Every name :func:`check_tier` accepts (the tiers, their ids and letters), for typing:
#: :func:`auv_gym.benchmark.evaluate` on one of these returns a ``BenchmarkResult``.
WaypointTierName = Literal[
    "calm", "currents", "noisy", "strong",
    "AUVWaypoint-Calm-v0", "AUVWaypoint-Currents-v0", "AUVWaypoint-Noisy-v0",
    "AUVWaypoint-Strong-v0", "a", "b", "c", "d",
]  # fmt: skip

#: Each tier's AUVConfig overrides (of the defaults).
TIER_OVERRIDES: MappingProxyType[str, MappingProxyType[str, Any]] = MappingProxyType({
    "calm": MappingProxyType({"current_model": "none", "sigma": 0.05}),
    "currents": MappingProxyType({"current_model": "gradient", "sigma": 0.05}),
    "noisy": MappingProxyType({"current_model": "gradient", "sigma": 0.25}),
    "strong": MappingProxyType({"current_model": "gradient", "sigma": 0.05,
                                "current_strength": 0.8,
                                "current_strength_units": "vehicle_speed"}),
})  # fmt: skip

#: Each tier's one-line label (the report's setting labels).
TIER_LABELS: MappingProxyType[str, str] = MappingProxyType({
    "calm": "(a) no currents, σ = 0.05",
    "currents": "(b) GP currents, σ = 0.05",
    "noisy": "(c) GP currents, σ = 0.25",
    "strong": "(d) strong GP currents (RMS 0.8 v), σ = 0.05",
})  # fmt: skip


def check_tier(tier: Any) -> str:
    """``tier`` as one of :data:`TIERS` (its Gymnasium id or its letter a..d of
    :data:`TIER_LETTERS`, as ``auv-gym score --tier`` takes, are accepted too); a
    ``ValueError`` naming ``tier`` and the allowed values otherwise."""
    by_alias = {v: k for k, v in TIER_IDS.items()} | {v: k for k, v in TIER_LETTERS.items()}
    if isinstance(tier, str) and tier in by_alias:
        return by_alias[tier]
    return check_choice("tier", tier, TIERS)


def tier_overrides(tier: str) -> dict[str, Any]:
    """A fresh dict of ``tier``'s AUVConfig overrides."""
    return dict(TIER_OVERRIDES[check_tier(tier)])


def tier_config(tier: str, base: AUVConfig | None = None, **overrides: Any) -> AUVConfig:
    """``tier``'s physics: ``base`` (default :class:`AUVConfig`) with the tier's overrides,
    then ``overrides`` (e.g. ``obs_mode``) on top."""
    cfg = (base or AUVConfig()).replace(**tier_overrides(tier))
    return cfg.replace(**overrides) if overrides else cfg
