"""Hyperparameters: one entry of the versioned, rl-baselines3-zoo-style YAML file.

``baselines/hyperparams/ppo.yml`` holds one entry per observation setting. An entry's
``env_kwargs`` are :class:`auv_gym.AUVConfig` fields; ``n_envs``, ``n_timesteps`` and
``normalize_reward`` configure the run; every other key is a ``stable_baselines3.PPO``
keyword (``learning_rate`` and ``clip_range`` may be ``"lin_<x>"``: decayed linearly to 0).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.utils import LinearSchedule

from auv_gym.config import AUVConfig
from auv_gym.validation import check_int

#: The versioned hyperparameter file (one entry per observation setting).
HYPERPARAMS_PATH = Path(__file__).resolve().parent.parent / "hyperparams" / "ppo.yml"
#: Observation settings with an entry in the YAML file and a shipped model.
SETTINGS: tuple[str, ...] = ("paper", "extended", "patch", "patch_strong")
#: YAML keys that are not ``stable_baselines3.PPO`` keywords.
_NON_PPO_KEYS = ("env_kwargs", "n_envs", "n_timesteps", "normalize_reward")
#: PPO keywords that may be schedules (``"lin_<x>"``).
_SCHEDULES = ("learning_rate", "clip_range")


@dataclass(frozen=True)
class Hyperparams:
    """One YAML entry: environment keywords, batch size in envs, budget, PPO keywords."""

    setting: str
    env_kwargs: dict[str, Any]
    n_envs: int
    n_timesteps: int
    normalize_reward: bool
    ppo_kwargs: dict[str, Any]

    @property
    def gamma(self) -> float:
        """PPO's discount (SB3's default 0.99 when the entry does not set it)."""
        return float(self.ppo_kwargs.get("gamma", 0.99))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _read_entry(setting: str, path: Path) -> dict[str, Any]:
    with open(path, encoding="utf-8") as fh:
        try:
            data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ValueError(f"{path} is not valid YAML: {' '.join(str(exc).split())}") from exc
    if not isinstance(data, dict) or setting not in data:
        allowed = sorted(map(str, data)) if isinstance(data, dict) else []
        raise ValueError(f"setting must be one of {allowed} (entries of {path}); got {setting!r}")
    entry = data[setting]
    if not isinstance(entry, dict) or not isinstance(entry.get("env_kwargs") or {}, dict):
        raise ValueError(f"{path}: entry {setting!r} must be a mapping with a mapping env_kwargs")
    return entry


def load_hyperparams(setting: str, path: str | os.PathLike[str] | None = None) -> Hyperparams:
    """The entry ``setting`` of the YAML file ``path`` (default :data:`HYPERPARAMS_PATH`).

    Everything is validated at once -- ``env_kwargs`` as :class:`auv_gym.AUVConfig`
    fields, the counts, the schedules -- so a typo fails here and not an hour into
    training. A damaged file or entry is a ``ValueError`` naming the file.
    """
    path = Path(path) if path is not None else HYPERPARAMS_PATH
    entry = _read_entry(setting, path)
    env_kwargs = dict(entry.get("env_kwargs") or {})
    try:
        AUVConfig().replace(**env_kwargs)  # validates names and ranges
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {setting}.env_kwargs: {exc}") from exc
    try:
        n_timesteps = int(float(entry.get("n_timesteps", 1e6)))
    except (TypeError, ValueError, OverflowError):
        raise ValueError(
            f"{path}: {setting}.n_timesteps must be a number; got {entry.get('n_timesteps')!r}"
        ) from None
    n_envs = entry.get("n_envs", 8)
    check_int("n_envs", n_envs, 1, 4096)
    check_int("n_timesteps", n_timesteps, 1)
    ppo_kwargs = {k: v for k, v in entry.items() if k not in _NON_PPO_KEYS}
    for key in _SCHEDULES:
        if key in ppo_kwargs:
            schedule(ppo_kwargs[key], key)
    return Hyperparams(
        setting=setting,
        env_kwargs=env_kwargs,
        n_envs=n_envs,
        n_timesteps=n_timesteps,
        normalize_reward=bool(entry.get("normalize_reward", False)),
        ppo_kwargs=ppo_kwargs,
    )


def schedule(value: Any, name: str = "learning_rate") -> Any:
    """A YAML number, or ``"lin_<x>"`` (zoo style): ``x`` decayed linearly to 0 over training.

    The linear schedule is SB3's own ``LinearSchedule`` class, so a saved model unpickles
    with stable-baselines3 alone.
    """
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"{name} must be a number or 'lin_<number>'; got {value!r}")
        try:
            start = float(value.removeprefix("lin_"))
        except ValueError:
            raise ValueError(f"{name} must be a number or 'lin_<number>'; got {value!r}") from None
        return LinearSchedule(start, 0.0, 1.0)
    return value


def make_model(hp: Hyperparams, env: Any, seed: int, *, tensorboard_log: str | None = None) -> PPO:
    """A fresh ``stable_baselines3.PPO`` with the entry's keywords, on the CPU."""
    kwargs = dict(hp.ppo_kwargs)
    policy = kwargs.pop("policy", "MlpPolicy")
    for key in _SCHEDULES:
        if key in kwargs:
            kwargs[key] = schedule(kwargs[key], key)
    return PPO(
        policy, env, seed=seed, tensorboard_log=tensorboard_log, device="cpu", verbose=0,
        **kwargs,
    )  # fmt: skip
