"""The trained models shipped with the package, by name.

    >>> from baselines import SHIPPED_MODELS
    >>> SHIPPED_MODELS["ppo_patch"].obs_mode
    'patch'

``ppo_<preset>`` are the PPO models of training seed 0 (``baselines/models/``, the ones
the evaluation tables were made with); ``best/<algo>_<preset>`` is each learned agent's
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
        path = self.path.with_suffix(".json")
        data: dict[str, Any] = json.loads(read_text(path))
        check_record_keys(data, str(path))
        return data


#: Record keys renamed in v0.1.0: the training YAML entry is a "preset" (a "setting" is
#: an evaluation tier).
RENAMED_KEYS: Mapping[str, str] = MappingProxyType({"setting": "preset"})


def check_record_keys(data: Mapping[str, Any], where: str) -> None:
    """``ValueError`` naming the key if the training record ``data`` (or its ``hyperparams``
    or ``args``) still carries a key of :data:`RENAMED_KEYS` (a record older than v0.1.0)."""
    for part, sub in (("", data), ("hyperparams.", data.get("hyperparams")),
                      ("args.", data.get("args"))):  # fmt: skip
        for old, new in RENAMED_KEYS.items():
            if isinstance(sub, Mapping) and old in sub:
                raise ValueError(f"{where}: key {part + old!r} was renamed {new!r} in v0.1.0 "
                                 f"(the training preset); rename it in the record")  # fmt: skip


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
    Loading leaves torch's thread count alone; :func:`auv_gym.benchmark.evaluate` runs the
    model on one thread by default (its ``torch_threads``; ``None`` keeps torch's).
    """
    model = shipped(name)
    sb3 = require_extra("stable_baselines3", "learn", "loading a shipped model")
    return getattr(sb3, _CLASSES[model.algo]).load(str(model.path), device="cpu")
