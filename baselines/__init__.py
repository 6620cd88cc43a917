"""Agents for ``AUVWaypoint-v0``: the paper's HJB feedback and stable-baselines3 policies.

Every agent has stable-baselines3's ``predict(observation, state=None, episode_start=None,
deterministic=...) -> (action, state)``, so one evaluation harness serves all of them.

The benchmark's reference agents are re-exported here, imported on first use (so that
``import baselines`` stays light): :class:`HJBOracleAgent` (:mod:`baselines.oracle`, the
world-frame HJB feedback in the episode's true current), :class:`HeadingLawAgent` and
:class:`CurrentCompensatingAgent` (:mod:`baselines.classical`); the shipped trained models,
:data:`SHIPPED_MODELS` and :func:`load_shipped` (:mod:`baselines.shipped`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from baselines.classical import CurrentCompensatingAgent, HeadingLawAgent
    from baselines.oracle import HJBOracleAgent
    from baselines.shipped import SHIPPED_MODELS, ShippedModel, load_shipped

#: Lazily re-exported names and the modules that define them.
_LAZY = {
    "HJBOracleAgent": "baselines.oracle",
    "HeadingLawAgent": "baselines.classical",
    "CurrentCompensatingAgent": "baselines.classical",
    "SHIPPED_MODELS": "baselines.shipped",
    "ShippedModel": "baselines.shipped",
    "load_shipped": "baselines.shipped",
}

__all__ = [
    "SHIPPED_MODELS",
    "CurrentCompensatingAgent",
    "HJBOracleAgent",
    "HeadingLawAgent",
    "ShippedModel",
    "load_shipped",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'baselines' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
