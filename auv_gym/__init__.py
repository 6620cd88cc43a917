"""auv_gym: a Gymnasium benchmark over the AUV waypoint-navigation model of
Anderson et al. (ASME DSCC 2012).

Importing the package registers ``AUVWaypoint-v0`` and the benchmark's tier ids
``AUVWaypoint-Calm-v0``, ``-Currents-v0``, ``-Noisy-v0`` and ``-Strong-v0`` (each with its
tier's config, :mod:`auv_gym.benchmark.tiers`; string entry points, so nothing heavy is
imported here). The main names are importable from the package and load lazily:
``AUVConfig``, ``HJBConfig``, ``solve_hjb``, ``UncertaintyField``, ``plan_waypoints``,
``Mission``, ``CurrentBank``.
"""

from __future__ import annotations

import importlib
from typing import Any

from gymnasium.envs.registration import register, registry

from auv_gym.benchmark.tiers import TIER_IDS, tier_overrides
from auv_gym.config import AUVConfig

__version__ = "0.1.0"

_LAZY = {
    "HJBConfig": "auv_gym.hjb",
    "solve_hjb": "auv_gym.hjb",
    "UncertaintyField": "auv_gym.fields",
    "plan_waypoints": "auv_gym.planning",
    "Mission": "auv_gym.planning",
    "CurrentBank": "auv_gym.currents",
}
__all__ = ["AUVConfig", "__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'auv_gym' has no attribute {name!r}")


if "AUVWaypoint-v0" not in registry:
    register(
        id="AUVWaypoint-v0",
        entry_point="auv_gym.envs.waypoint:AUVWaypointEnv",
        vector_entry_point="auv_gym.envs.vector:AUVWaypointVectorEnv",
    )

# AUVInformative-v0 and its budget tiers (docs/MODEL.md §6); the budgets live in
# auv_gym.envs.informative_config.BUDGET_TIERS (kept in step by tests/test_informative_env.py).
for _id, _budget in (
    ("AUVInformative-Short-v0", 40.0),
    ("AUVInformative-v0", 80.0),
    ("AUVInformative-Long-v0", 120.0),
):
    if _id not in registry:
        register(
            id=_id,
            entry_point="auv_gym.envs.informative:AUVInformativeEnv",
            vector_entry_point="auv_gym.envs.informative_vector:AUVInformativeVectorEnv",
            kwargs={"time_budget": _budget},
        )

# The waypoint benchmark's tiers (auv_gym.benchmark.tiers), each with its config.
for _tier, _id in TIER_IDS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point="auv_gym.envs.waypoint:AUVWaypointEnv",
            vector_entry_point="auv_gym.envs.vector:AUVWaypointVectorEnv",
            kwargs=tier_overrides(_tier),
        )
