"""The trained models shipped with the package, by name.

    >>> from baselines import SHIPPED_MODELS
    >>> SHIPPED_MODELS["ppo_patch"].obs_mode
    'patch'

``ppo_<setting>`` are the PPO models of training seed 0 (``baselines/models/``, the ones
the evaluation tables were made with); ``best/<algo>_<setting>`` is each learned agent's
best training seed (``baselines/models/best/``, chosen by ``auv-gym ship-best``; its
JSON record says which seed); ``informative/ppo_informative`` acts on ``AUVInformative-v0``'s
flat observation (``obs_mode`` ``"informative"``; issue 19, ``results/informative/learned``).
:func:`load_shipped` loads one with stable-baselines3
(``pip install "auv_gym[learn]"``); the table itself needs nothing beyond the core install.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from auv_gym.files import read_text
from auv_gym.validation import require_extra

#: The folder of the shipped model files.
MODELS_DIR = Path(__file__).resolve().parent / "models"

#: SB3 class name of each algorithm prefix of a model name.
_CLASSES = {"ppo": "PPO", "sac": "SAC", "td3": "TD3"}


@dataclass(frozen=True)
class ShippedModel:
    """One shipped model: its name, algorithm, the observation it acts on and its file."""

    name: str
    algo: str
    obs_mode: str
    path: Path

    @property
    def record(self) -> dict[str, Any]:
        """The training record beside the zip (command, seed, steps, wall time, curve)."""
        data: dict[str, Any] = json.loads(read_text(self.path.with_suffix(".json")))
        return data


def _entry(name: str, obs_mode: str) -> tuple[str, ShippedModel]:
    algo = Path(name).name.split("_")[0]
    return name, ShippedModel(name, algo, obs_mode, MODELS_DIR / f"{name}.zip")


#: Every shipped model by name (read-only), with the observation it acts on.
SHIPPED_MODELS: Mapping[str, ShippedModel] = MappingProxyType(
    dict(
        _entry(name, obs_mode)
        for name, obs_mode in (
            ("ppo_paper", "paper"),
            ("ppo_extended", "extended"),
            ("ppo_patch", "patch"),
            ("ppo_patch_strong", "patch"),
            ("best/ppo_paper", "paper"),
            ("best/ppo_extended", "extended"),
            ("best/ppo_patch", "patch"),
            ("best/ppo_patch_strong", "patch"),
            ("best/sac_paper", "paper"),
            ("best/sac_extended", "extended"),
            ("best/td3_paper", "paper"),
            ("best/td3_extended", "extended"),
            ("informative/ppo_informative", "informative"),
        )
    )
)


def shipped(name: str) -> ShippedModel:
    """The :class:`ShippedModel` called ``name``; ``ValueError`` listing the names if none is."""
    if not isinstance(name, str) or name not in SHIPPED_MODELS:
        raise ValueError(
            f"no shipped model named {name!r}; shipped models: {', '.join(SHIPPED_MODELS)}"
        )
    return SHIPPED_MODELS[name]


def load_shipped(name: str) -> Any:
    """The shipped model ``name`` loaded with stable-baselines3 on the CPU.

    It acts on raw observations of its ``obs_mode`` (``SHIPPED_MODELS[name].obs_mode``);
    rewards were normalised during training only. ``ValueError`` for an unknown name (the
    message lists the shipped ones), ``ImportError`` naming the ``learn`` extra without SB3.
    """
    model = shipped(name)
    sb3 = require_extra("stable_baselines3", "learn", "loading a shipped model")
    return getattr(sb3, _CLASSES[model.algo]).load(str(model.path), device="cpu")
