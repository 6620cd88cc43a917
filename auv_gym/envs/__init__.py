"""Environments: ``AUVWaypoint-v0`` single (:mod:`.waypoint`) and native vector (:mod:`.vector`)."""

from auv_gym.envs.common import WorldState
from auv_gym.envs.waypoint import AUVWaypointEnv

__all__ = ["AUVWaypointEnv", "WorldState"]
