"""The benchmark's mission cost: eq. 9 for a completed mission, a fixed charge otherwise.

Shared by :mod:`auv_gym.benchmark` (the suite's scoring) and ``baselines.evaluation``
(the full evaluation), so both charge a failure the same way.
"""

from __future__ import annotations

from auv_gym.config import AUVConfig


def failure_cost(config: AUVConfig, n_waypoints: int) -> float:
    """The benchmark's charge for a failed mission: ``(1 + eps) T_max + boundary_penalty``.

    ``T_max = config.mission_time_limit(n_waypoints)`` (``n_waypoints`` counts the start).
    A completed mission ends before ``T_max`` and pays at most ``1 + eps u^2 <= 1 + eps``
    per unit time (eq. 9, ``|u| <= 1``) and no boundary penalty, so its cost is at most
    ``(1 + eps) T_max``: the charge exceeds it by ``boundary_penalty`` (docs/MODEL.md).
    """
    return config.failure_cost(n_waypoints)


def mission_cost(cost: float, reached_all: bool, failure: float) -> float:
    """The benchmark's mission cost: the eq.-9 ``cost`` of a completed mission (every
    waypoint reached), ``failure`` otherwise (lost, or stopped by the time limit)."""
    return float(cost) if reached_all else float(failure)
