"""The training and evaluation environments: the native batched env behind SB3's API.

Both are :class:`baselines.sb3_vec.NativeVecEnv` inside SB3's ``VecMonitor``. Rewards may
be normalised during training (``VecNormalize(norm_obs=False)``); observations never are,
so a saved model acts on raw environment observations with ``PPO.load`` (``SAC.load``,
``TD3.load``) alone. The evaluation env runs at the environment's *default* control step
``dt`` -- the step the benchmark is evaluated at -- whatever ``dt`` the agent trains with.

Why a coarse training step: a 2-unit leg takes ~14 time units, ~700 control steps at the
default ``dt`` = 0.02 (~2800 at 0.005), a long credit-assignment horizon for PPO; at
``dt`` = 0.05 it is ~280. The learned policy is a smooth MLP feedback ``u(obs)``, so it
does not chatter when applied at a finer step (unlike a tabulated bang-bang law).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from baselines.sb3_vec import NativeVecEnv
from baselines.training.oracle_shaping import OracleShaping, make_pool_env
from baselines.training.shaping import DistanceShaping, RandomBackground


def make_train_env(
    env_kwargs: Mapping[str, Any],
    n_envs: int,
    seed: int,
    *,
    normalize_reward: bool = False,
    gamma: float = 0.99,
    env_id: str = "AUVWaypoint-v0",
    shaping: Mapping[str, Any] | None = None,
    pool: Mapping[str, Any] | None = None,
) -> Any:
    """``VecMonitor(NativeVecEnv)``, optionally inside ``VecNormalize(norm_obs=False)``.

    Sub-environment ``i`` is seeded with ``seed + i`` (its own generator, see
    :class:`auv_gym.envs.vector.AUVWaypointVectorEnv`). ``shaping`` (training only):
    :class:`baselines.training.shaping.DistanceShaping`'s keywords, applied inside the
    monitor's record of the raw returns. ``pool`` (training only, AUVWaypoint): missions from
    a pool of pre-solved legs (:class:`baselines.training.oracle_shaping.MissionPoolVecEnv`),
    with ``pool["shaping"]`` shaped by the oracle's potential
    (:class:`~baselines.training.oracle_shaping.OracleShaping`), also outside the monitor.
    """
    native: Any = NativeVecEnv.make(n_envs, env_id, **dict(env_kwargs)) if pool is None else \
        make_pool_env(env_kwargs, n_envs, seed, pool)  # fmt: skip
    venv: Any = VecMonitor(native)
    venv.seed(seed)
    if pool is not None and pool["shaping"]:
        venv = OracleShaping(venv, gamma=gamma)
    if shaping:
        sh = dict(shaping)
        background = sh.pop("background", 0.0)
        venv = DistanceShaping(venv, gamma=gamma, **sh)
        if background:
            venv = RandomBackground(venv, max_background=background, seed=seed)
    if normalize_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=gamma)
    return venv


def eval_env_kwargs(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The training keywords with the control step ``dt`` back at the env's default."""
    out = dict(env_kwargs)
    out.pop("dt", None)
    out.pop("n_substeps", None)
    return out


def make_eval_env(
    env_kwargs: Mapping[str, Any],
    n_envs: int,
    seed: int,
    *,
    wrap_normalize: bool = True,
    env_id: str = "AUVWaypoint-v0",
    shaped: bool = False,
    background: bool = False,
) -> Any:
    """The evaluation env: raw rewards, default ``dt``, wrapped like the training env.

    With ``wrap_normalize`` (a reward-normalised training env) it is wrapped in a
    pass-through ``VecNormalize`` (no statistics used) so that SB3's ``EvalCallback``
    finds the same wrapper types as in the training env; with ``shaped`` (a shaped
    training env) it holds a :class:`~baselines.training.shaping.DistanceShaping` of
    weight 0 for the same reason (the evaluation's rewards are the env's own).
    """
    venv: Any = VecMonitor(NativeVecEnv.make(n_envs, env_id, **eval_env_kwargs(env_kwargs)))
    venv.seed(seed)
    if shaped:  # the training env's wrapper layout, with weight 0: rewards unchanged
        venv = DistanceShaping(venv, distance_weight=0.0, gamma=1.0)
    if background:  # likewise a RandomBackground of b = 0: observations and rewards unchanged
        venv = RandomBackground(venv, max_background=0.0, seed=seed)
    if not wrap_normalize:
        return venv
    return VecNormalize(venv, training=False, norm_obs=False, norm_reward=False)
