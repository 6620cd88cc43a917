"""Hyperparameters: one entry of a versioned, rl-baselines3-zoo-style YAML file.

``baselines/hyperparams/<algo>.yml`` (``ppo.yml``, ``sac.yml``, ``td3.yml``) holds one
entry per observation preset. An entry's ``env_kwargs`` are :class:`auv_gym.AUVConfig`
fields; ``n_envs``, ``n_timesteps`` and ``normalize_reward`` configure the run;
``noise_type`` / ``noise_std`` (zoo style, off-policy only) give Gaussian action noise
``N(0, noise_std^2)`` per action component; ``critic_init`` (off-policy only) starts every
critic head and its target at that ``Q`` (:func:`init_critic`); every other key is a keyword of the
algorithm's stable-baselines3 class (``learning_rate`` and PPO's ``clip_range`` may be
``"lin_<x>"``: decayed linearly to 0).
"""

from __future__ import annotations

import dataclasses
import inspect
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
import yaml
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.utils import LinearSchedule

from auv_gym.config import AUVConfig
from auv_gym.files import read_text
from auv_gym.validation import check_choice, check_int
from baselines.training.args import ALGOS, HYPERPARAMS_DIR, hyperparams_path
from baselines.training.oracle_shaping import check_pool_spec
from baselines.training.shaping import DISTANCES

#: PPO's hyperparameter file (one entry per observation preset).
HYPERPARAMS_PATH = HYPERPARAMS_DIR / "ppo.yml"
#: Observation presets with an entry in the PPO file and a shipped model.
PRESETS: tuple[str, ...] = ("paper", "extended", "patch", "patch_strong")
#: The stable-baselines3 class of each algorithm the trainer trains.
ALGO_CLASSES: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}
#: YAML keys that are not keywords of the algorithm's class.
_NON_PPO_KEYS = ("env_kwargs", "n_envs", "n_timesteps", "normalize_reward", "env_id", "shaping",
                 "pool", "critic_init")  # fmt: skip
#: The environments an entry may name with ``env_id`` (default ``AUVWaypoint-v0``).
ENV_IDS = ("AUVWaypoint-v0", "AUVInformative-Short-v0", "AUVInformative-v0",
           "AUVInformative-Long-v0")  # fmt: skip
_NOISE_KEYS = ("noise_type", "noise_std")
#: Keywords the trainer sets itself (not allowed in the YAML file).
_RESERVED = ("self", "env", "seed", "device", "verbose", "tensorboard_log", "action_noise",
             "_init_setup_model")  # fmt: skip
#: Keywords that may be schedules (``"lin_<x>"``), per algorithm.
_SCHEDULES = ("learning_rate", "clip_range")


@dataclass(frozen=True)
class Hyperparams:
    """One YAML entry: environment keywords, batch size in envs, budget, the algorithm's
    keywords (``algo_kwargs``) and, off-policy, the action noise (``{"type", "std"}``)."""

    preset: str
    env_kwargs: dict[str, Any]
    n_envs: int
    n_timesteps: int
    normalize_reward: bool
    algo_kwargs: dict[str, Any]
    algo: str = "ppo"
    action_noise: dict[str, Any] | None = field(default=None)
    env_id: str = "AUVWaypoint-v0"
    shaping: dict[str, Any] | None = field(default=None)
    #: Training missions from a pool of pre-solved legs, optionally oracle-shaped
    #: (:func:`baselines.training.oracle_shaping.check_pool_spec`; AUVWaypoint only).
    pool: dict[str, Any] | None = field(default=None)
    critic_init: float | None = None

    @property
    def oracle_shaped(self) -> bool:
        """Whether the training reward is shaped by the oracle's potential."""
        return bool(self.pool and self.pool["shaping"])

    @property
    def ppo_kwargs(self) -> dict[str, Any]:
        """The algorithm's keywords (the name from when the trainer trained PPO only)."""
        return self.algo_kwargs

    @property
    def gamma(self) -> float:
        """The discount (SB3's default 0.99 when the entry does not set it)."""
        return float(self.algo_kwargs.get("gamma", 0.99))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _read_entry(preset: str, path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(read_text(path))
    except yaml.YAMLError as exc:
        raise ValueError(f"{path} is not valid YAML: {' '.join(str(exc).split())}") from exc
    if not isinstance(data, dict) or preset not in data:
        allowed = sorted(map(str, data)) if isinstance(data, dict) else []
        raise ValueError(f"preset must be one of {allowed} (entries of {path}); got {preset!r}")
    entry = data[preset]
    if not isinstance(entry, dict) or not isinstance(entry.get("env_kwargs") or {}, dict):
        raise ValueError(f"{path}: entry {preset!r} must be a mapping with a mapping env_kwargs")
    return entry


def _algo_keywords(algo: str) -> set[str]:
    params = inspect.signature(ALGO_CLASSES[algo]).parameters
    return set(params) - set(_RESERVED)


def _action_noise(entry: dict[str, Any], algo: str, where: str) -> dict[str, Any] | None:
    """The entry's ``noise_type`` / ``noise_std`` pair, checked (``None`` if absent)."""
    if not any(k in entry for k in _NOISE_KEYS):
        return None
    if algo == "ppo":
        raise ValueError(f"{where}: noise_type / noise_std are for off-policy algorithms, not ppo")
    kind, std = entry.get("noise_type"), entry.get("noise_std")
    if kind != "normal":
        raise ValueError(f"{where}.noise_type must be 'normal'; got {kind!r}")
    if isinstance(std, bool) or not isinstance(std, (int, float)) or not 0 < std <= 10:
        raise ValueError(f"{where}.noise_std must be a number in (0, 10]; got {std!r}")
    return {"type": "normal", "std": float(std)}


def load_hyperparams(
    preset: str, path: str | os.PathLike[str] | None = None, algo: str = "ppo"
) -> Hyperparams:
    """The entry ``preset`` of the YAML file ``path`` (default ``<algo>.yml``,
    :func:`hyperparams_path`).

    Everything is validated at once -- ``env_kwargs`` as :class:`auv_gym.AUVConfig`
    fields, the counts, the schedules, every other key as a keyword of the algorithm's
    stable-baselines3 class -- so a typo fails here and not an hour into training. A
    damaged file or entry is a ``ValueError`` naming the file.
    """
    path = Path(path) if path is not None else hyperparams_path(algo)
    check_choice("algo", algo, ALGOS)
    entry = _read_entry(preset, path)
    env_kwargs = dict(entry.get("env_kwargs") or {})
    env_id = entry.get("env_id", "AUVWaypoint-v0")
    check_choice(f"{path}: {preset}.env_id", env_id, ENV_IDS)
    try:
        _check_env_kwargs(env_id, env_kwargs)  # validates names and ranges
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {preset}.env_kwargs: {exc}") from exc
    try:
        n_timesteps = int(float(entry.get("n_timesteps", 1e6)))
    except (TypeError, ValueError, OverflowError):
        raise ValueError(
            f"{path}: {preset}.n_timesteps must be a number; got {entry.get('n_timesteps')!r}"
        ) from None
    n_envs = entry.get("n_envs", 8)
    check_int("n_envs", n_envs, 1, 4096)
    check_int("n_timesteps", n_timesteps, 1)
    noise = _action_noise(entry, algo, f"{path}: {preset}")
    algo_kwargs = {k: v for k, v in entry.items() if k not in (*_NON_PPO_KEYS, *_NOISE_KEYS)}
    unknown = sorted(set(algo_kwargs) - _algo_keywords(algo))
    if unknown:
        raise ValueError(
            f"{path}: {preset}: {unknown} are not stable_baselines3.{algo.upper()} keywords "
            f"(nor one of {[*_NON_PPO_KEYS, *_NOISE_KEYS]})"
        )
    for key in _SCHEDULES:
        if key in algo_kwargs:
            schedule(algo_kwargs[key], key)
    return Hyperparams(
        preset=preset,
        env_kwargs=env_kwargs,
        n_envs=n_envs,
        n_timesteps=n_timesteps,
        normalize_reward=bool(entry.get("normalize_reward", False)),
        algo_kwargs=algo_kwargs,
        algo=algo,
        action_noise=noise,
        env_id=env_id,
        shaping=_shaping(entry, env_id, f"{path}: {preset}"),
        pool=_pool(entry, env_id, env_kwargs, f"{path}: {preset}"),
        critic_init=_critic_init(entry, algo, f"{path}: {preset}"),
    )


def _critic_init(entry: dict[str, Any], algo: str, where: str) -> float | None:
    """The entry's ``critic_init`` (off-policy only): a finite number, or absent."""
    if "critic_init" not in entry:
        return None
    val = entry["critic_init"]
    if algo == "ppo":
        raise ValueError(f"{where}.critic_init is for off-policy algorithms, not ppo")
    if isinstance(val, bool) or not isinstance(val, (int, float)) or not abs(val) <= 1e6:
        raise ValueError(f"{where}.critic_init must be a number in [-1e6, 1e6]; got {val!r}")
    return float(val)


def init_critic(model: Any, value: float) -> None:
    """Start every critic head of an SB3 off-policy ``model`` (SAC, TD3; sb3-contrib TQC)
    at ``Q ~ value``: the output layer's bias is set to ``value`` (its weights keep their
    small random init), then the target critic is copied from the critic.

    Why (results/sac_diagnosis/README.md): a fresh critic outputs ``Q ~ 0``, above every
    true value of this task (a policy that never finishes is worth about ``-dt / (1 -
    gamma)`` = -50), the early entropy bonus lifts it above 0, and the target network
    removes such an offset only at about ``tau (1 - gamma)`` per gradient step. While
    ``Q > 0`` every terminal transition (target ``r`` alone) is worth less than going on,
    so the learner avoids the final waypoint. Starting at the time-limit value removes the
    offset, but not, alone, the circling (the entropy coefficient's start does that).
    """
    critic = model.critic
    for head in critic.q_networks:
        last = [m for m in head.modules() if isinstance(m, th.nn.Linear)][-1]
        with th.no_grad():
            last.bias.fill_(value)
    target = getattr(model, "critic_target", None)
    if target is not None:
        target.load_state_dict(critic.state_dict())


def _check_env_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> None:
    """``env_kwargs`` as the env's config fields (AUVInformative: also ``field``)."""
    if env_id == "AUVWaypoint-v0":
        AUVConfig().replace(**env_kwargs)
        return
    from auv_gym.envs.informative_config import config_from_kwargs

    rest = dict(env_kwargs)
    if rest.pop("field", "random") not in ("random", "default"):
        raise ValueError("field must be 'random' or 'default' in a hyperparameter file")
    config_from_kwargs(None, rest)


def _shaping(entry: dict[str, Any], env_id: str, where: str) -> dict[str, Any] | None:
    """The entry's training-only ``shaping: {distance_weight: w[, background: b]
    [, distance: euclidean|geodesic]}`` (AUVInformative only;
    :mod:`baselines.training.shaping`)."""
    if "shaping" not in entry:
        return None
    sh = entry["shaping"]
    if (env_id == "AUVWaypoint-v0" or not isinstance(sh, dict) or "distance_weight" not in sh
            or not set(sh) <= {"distance_weight", "background", "distance"}):  # fmt: skip
        raise ValueError(
            f"{where}.shaping must be {{distance_weight: w[, background: b][, distance: d]}} "
            f"on an AUVInformative env; got {sh!r}"
        )
    out: dict[str, Any] = {}
    for key, val in sh.items():
        if key == "distance":
            if val not in DISTANCES:
                raise ValueError(
                    f"{where}.shaping.distance must be one of {DISTANCES}; got {val!r}"
                )
            out[key] = val
        elif isinstance(val, bool) or not isinstance(val, (int, float)) or not 0 <= val <= 1e3:
            raise ValueError(f"{where}.shaping.{key} must be a number in [0, 1e3]; got {val!r}")
        else:
            out[key] = float(val)
    return out


def _pool(
    entry: dict[str, Any], env_id: str, env_kwargs: dict[str, Any], where: str
) -> dict[str, Any] | None:
    """The entry's training-only ``pool: {tier, ...}`` (AUVWaypoint only;
    :func:`baselines.training.oracle_shaping.check_pool_spec`)."""
    if "pool" not in entry:
        return None
    if env_id != "AUVWaypoint-v0":
        raise ValueError(f"{where}.pool is for AUVWaypoint-v0 only; got env_id {env_id!r}")
    return check_pool_spec(entry["pool"], env_kwargs, f"{where}.pool")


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


def make_model(hp: Hyperparams, env: Any, seed: int, *, tensorboard_log: str | None = None) -> Any:
    """A fresh stable-baselines3 model of ``hp.algo`` with the entry's keywords, on the CPU
    (with ``NormalActionNoise(0, std)`` on every action component when the entry has noise)."""
    kwargs = dict(hp.algo_kwargs)
    policy = kwargs.pop("policy", "MlpPolicy")
    for key in _SCHEDULES:
        if key in kwargs:
            kwargs[key] = schedule(kwargs[key], key)
    if hp.action_noise is not None:
        n = int(np.prod(env.action_space.shape))
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n), hp.action_noise["std"] * np.ones(n))
    cls = ALGO_CLASSES[hp.algo]
    model = cls(
        policy, env, seed=seed, tensorboard_log=tensorboard_log, device="cpu", verbose=0,
        **kwargs,
    )  # fmt: skip
    if hp.critic_init is not None:
        init_critic(model, hp.critic_init)
    return model
