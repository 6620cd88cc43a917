"""Per-episode seeds of the evaluation (common random numbers): a function of the run's
seed and the mission's name only, never of the agent, the setting or the other missions."""

from __future__ import annotations

import zlib

import numpy as np


def mission_key(mission: str) -> int:
    """A stable 32-bit key of a mission's name: ``zlib.crc32(name.encode("utf-8"))``."""
    return zlib.crc32(mission.encode("utf-8"))


def episode_seeds(seed: int, mission: str, episodes: int) -> list[int]:
    """Per-episode seeds of the mission named ``mission``.

    ``SeedSequence([seed, crc32(mission)]).generate_state(episodes, uint32)``: independent of
    the agent, the setting and the mission's position among the missions evaluated.
    """
    if not isinstance(mission, str):
        raise ValueError(f"mission must be a mission name (str); got {mission!r}")
    state = np.random.SeedSequence([seed, mission_key(mission)]).generate_state(episodes, np.uint32)
    return [int(s) for s in state]
