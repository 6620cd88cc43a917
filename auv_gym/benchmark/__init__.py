"""The fixed, versioned evaluation suite ``waypoint-v1``: score any policy in a minute.

    >>> import numpy as np
    >>> from auv_gym.benchmark import evaluate
    >>> result = evaluate(lambda obs: np.clip(3.0 * obs[:, 1], -1, 1), tier="calm")  # doctest: +SKIP
    >>> result.score, result.ci, result.leg_score  # doctest: +SKIP

The tiers (:data:`TIERS`, registered as :data:`TIER_IDS`) are :mod:`~auv_gym.benchmark.tiers`;
the suite's fixed missions, legs, placements and seeds and the shipped per-episode
references of the blind HJB law and the oracle are :mod:`~auv_gym.benchmark.suite`;
:func:`evaluate` and :func:`get_normalized_score` are :mod:`~auv_gym.benchmark.scoring`.
Scoring needs gymnasium, numpy and scipy only (never torch, numba or matplotlib).
docs/BENCHMARK.md describes the suite.

Only the tiers are imported eagerly (``import auv_gym`` registers the tier ids with them);
the other names load on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from auv_gym.benchmark.tiers import TIER_IDS, TIERS, check_tier, tier_config

SUITE_VERSION = "waypoint-v1"

_LAZY = {
    "evaluate": "auv_gym.benchmark.scoring",
    "BenchmarkResult": "auv_gym.benchmark.scoring",
    "get_normalized_score": "auv_gym.benchmark.scoring",
    "load_references": "auv_gym.benchmark.suite",
    "load_suite": "auv_gym.benchmark.suite",
    "References": "auv_gym.benchmark.suite",
    "Suite": "auv_gym.benchmark.suite",
    "failure_cost": "auv_gym.benchmark.costs",
    "mission_cost": "auv_gym.benchmark.costs",
    "run_batch": "auv_gym.benchmark.rollout",
    "INFORMATIVE_TIERS": "auv_gym.benchmark.informative_suite",
    "INFORMATIVE_TIER_IDS": "auv_gym.benchmark.informative_suite",
    "INFORMATIVE_VERSION": "auv_gym.benchmark.informative_suite",
    "load_informative_suite": "auv_gym.benchmark.informative_suite",
    "load_informative_references": "auv_gym.benchmark.informative_suite",
    "evaluate_informative": "auv_gym.benchmark.informative_scoring",
    "InformativeResult": "auv_gym.benchmark.informative_scoring",
    "tier_physics": "auv_gym.benchmark.informative_suite",
}
__all__ = ["SUITE_VERSION", "TIERS", "TIER_IDS", "check_tier", "tier_config", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'auv_gym.benchmark' has no attribute {name!r}")
