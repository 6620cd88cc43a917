"""auv_gym: a Gymnasium benchmark over the AUV waypoint-navigation model of
Anderson et al. (ASME DSCC 2012).

Importing the package registers ``AUVWaypoint-v0`` (string entry points, so nothing heavy
is imported here).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from auv_gym.config import AUVConfig

__version__ = "0.1.0"
__all__ = ["AUVConfig", "__version__"]

if "AUVWaypoint-v0" not in registry:
    register(
        id="AUVWaypoint-v0",
        entry_point="auv_gym.envs.waypoint:AUVWaypointEnv",
        vector_entry_point="auv_gym.envs.vector:AUVWaypointVectorEnv",
    )
