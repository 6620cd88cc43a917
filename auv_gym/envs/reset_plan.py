"""The plan a waypoint env's ``reset`` commits: every argument checked first.

Each ``reset`` builds its whole plan here (from the checks in :mod:`auv_gym.envs.options`)
and only then changes state, so a reset that raises leaves the environment exactly as it
was. The plan also carries the config in force, with its current bank and the make-time
mission re-validated under it (:class:`ConfigPlan`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.currents import CurrentBank
from auv_gym.envs import common
from auv_gym.envs.common import PlacementTuple
from auv_gym.envs.options import (
    RESET_OPTIONS,
    VECTOR_RESET_OPTIONS,
    check_heading,
    check_headings,
    check_missions,
    check_options,
    check_placement,
    check_placements,
    check_reset_mask,
    check_seed,
    check_vector_seeds,
    episode_config,
)
from auv_gym.validation import check_memory

#: Memory the vector env's noise buffer may take (``num_envs noise_chunk n_substeps``
#: pairs of float64): 2 GiB; the default (1024 envs) takes 4 MiB.
MAX_VECTOR_NOISE_BYTES = 2 * 2**30


class ConfigPlan(NamedTuple):
    """The config a reset starts episodes with, and what depends on it."""

    config: AUVConfig
    bank: CurrentBank | None
    """The shared current bank for ``config`` (``None`` without currents)."""
    default_mission: np.ndarray | None
    """The make-time mission, validated under ``config`` (``None``: draw random ones)."""

    @classmethod
    def make(cls, config: AUVConfig, mission: np.ndarray | None) -> ConfigPlan:
        """The plan of the make-time ``config`` and ``mission`` (already validated under it):
        the bank is built or taken from the cache, and raises ``ValueError`` if its grid does
        not resolve the kernel."""
        return cls(config, CurrentBank.from_config(config), mission)


# -- config -------------------------------------------------------------------------------
def plan_config(
    make_config: AUVConfig,
    make_mission: np.ndarray | None,
    current: ConfigPlan,
    options: Mapping[str, Any],
) -> ConfigPlan:
    """The :class:`ConfigPlan` of a reset: ``current`` unless ``options`` has ``"config"``.

    A new config gets its bank (built or taken from the cache; it raises if the grid does
    not resolve the kernel) and the make-time mission re-validated under it.
    """
    cfg = episode_config(make_config, current.config, options)
    if cfg is current.config:
        return current
    bank = CurrentBank.from_config(cfg)
    if make_mission is None:
        mission = None
    elif cfg == make_config:
        mission = make_mission
    else:
        mission = common.coerce_mission(make_mission, cfg)
    return ConfigPlan(cfg, bank, mission)


def check_vector_noise(num_envs: int, config: AUVConfig) -> None:
    """Refuse a noise buffer over :data:`MAX_VECTOR_NOISE_BYTES` before allocating it."""
    check_memory(
        "num_envs, noise_chunk, n_substeps",
        16 * num_envs * config.noise_chunk * config.n_substeps,
        MAX_VECTOR_NOISE_BYTES,
        f"{num_envs} envs x {config.noise_chunk} x {config.n_substeps} x 2 float64",
    )


class VectorResetPlan(NamedTuple):
    """Everything a vector ``reset`` commits, all checked."""

    config: ConfigPlan
    indices: np.ndarray
    """Sub-environments to reset, ``(k,)`` int (all of them without ``reset_mask``)."""
    seeds: list[int | None] | None
    """One seed per sub-environment (``num_envs``), or ``None`` to keep the generators."""
    missions: list[np.ndarray] | None
    """One mission per sub-environment (``num_envs``), or ``None`` to draw as usual."""
    headings: list[float] | None
    """One start heading per sub-environment (``num_envs``), or ``None`` to draw."""
    placements: list[PlacementTuple] | None = None
    """One current placement per sub-environment (``num_envs``), or ``None`` to draw."""
    width: int = 2
    """Most waypoints of a mission this reset starts (the vector env's buffer width)."""


def plan_vector_reset(
    make_config: AUVConfig,
    make_mission: np.ndarray | None,
    current: ConfigPlan,
    num_envs: int,
    *,
    first: bool,
    seed: Any,
    options: Any,
) -> VectorResetPlan:
    """Check every argument of a vector ``reset`` (see the vector env's docstring)."""
    opts = check_options(options, VECTOR_RESET_OPTIONS)
    index = check_reset_mask(opts.get("reset_mask"), num_envs)
    if index is not None and first:
        raise ValueError("the first reset must be a full one (no reset_mask)")
    plan = plan_config(make_config, make_mission, current, opts)
    if plan is not current:
        if index is not None:
            raise ValueError(
                "options['config'] can only change the config in a full reset (without "
                "reset_mask): the running sub-environments share it"
            )
        check_vector_noise(num_envs, plan.config)
    indices = np.arange(num_envs) if index is None else index
    missions = check_missions(opts, num_envs, plan.config)
    width = mission_width(plan, missions, indices)
    check_memory(
        "num_envs, mission", 16 * num_envs * width, MAX_VECTOR_NOISE_BYTES,
        f"{num_envs} envs x {width} waypoints x 2 float64",
    )  # fmt: skip
    return VectorResetPlan(
        config=plan,
        indices=indices,
        seeds=check_vector_seeds(seed, num_envs),
        missions=missions,
        headings=check_headings(opts.get("heading"), num_envs),
        placements=check_placements(opts.get("current_placements"), num_envs, plan.bank),
        width=width,
    )


def mission_width(plan: ConfigPlan, missions: list[np.ndarray] | None, indices: np.ndarray) -> int:
    """Most waypoints of a mission a reset of ``indices`` or a later autoreset starts: the
    given ones, and the make-time mission, else ``random_mission_waypoints`` random ones."""
    default = plan.config.random_mission_waypoints
    if plan.default_mission is not None:
        default = len(plan.default_mission)
    if missions is None:
        return default
    return max(default, *(len(missions[i]) for i in indices))


class SingleResetPlan(NamedTuple):
    """Everything a single ``reset`` commits, all checked (``None``: draw as usual)."""

    config: ConfigPlan
    seed: int | None
    mission: np.ndarray | None
    heading: float | None
    placement: PlacementTuple | None


def plan_single_reset(
    make_config: AUVConfig,
    make_mission: np.ndarray | None,
    current: ConfigPlan,
    *,
    seed: Any,
    options: Any,
) -> SingleResetPlan:
    """Check every argument of a single ``reset`` (see the env's docstring)."""
    opts = check_options(options, RESET_OPTIONS)
    seed = check_seed(seed)
    plan = plan_config(make_config, make_mission, current, opts)
    mission, heading, placement = (opts.get(k) for k in ("mission", "heading", "current_placement"))
    return SingleResetPlan(
        plan,
        seed,
        None if mission is None else common.coerce_mission(mission, plan.config),
        None if heading is None else check_heading(heading),
        None if placement is None else check_placement(placement, plan.bank),
    )
