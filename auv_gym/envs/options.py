"""Checks of reset options, seeds and actions for both environments.

Every function here is pure: it checks and converts its input, or raises ``ValueError``
naming the option (``"action"``, ``"seed"``, ``"heading"``, ``"mission"``, ``"missions"``,
``"reset_mask"``, ``"current_placement(s)"``, ``"config"`` or an :class:`~auv_gym.config.AUVConfig` field), and
changes no environment state. Each ``reset`` builds its whole plan here first and only
then commits it, so a reset that raises leaves the environment exactly as it was.

The option names, the start-heading check and :func:`episode_config` live in
:mod:`auv_gym.envs.common` (their old home) and are re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.envs import common
from auv_gym.envs.common import (
    MAKE_ONLY_FIELDS,
    RESET_OPTIONS,
    VECTOR_RESET_OPTIONS,
    check_heading,
    episode_config,
)
from auv_gym.validation import (
    NOT_NUMBERS,
    as_real,
    as_real_array,
    check_int,
    check_memory,
    describe,
)

__all__ = [
    "MAKE_ONLY_FIELDS",
    "MAX_VECTOR_NOISE_BYTES",
    "RESET_OPTIONS",
    "VECTOR_RESET_OPTIONS",
    "ConfigPlan",
    "SingleResetPlan",
    "VectorResetPlan",
    "check_heading",
    "check_headings",
    "check_missions",
    "check_placement",
    "check_placements",
    "check_options",
    "check_reset_mask",
    "check_seed",
    "check_vector_noise",
    "check_vector_seeds",
    "episode_config",
    "plan_config",
    "plan_single_reset",
    "plan_vector_reset",
    "single_action",
    "vector_actions",
]

#: Memory the vector env's noise buffer may take (``num_envs noise_chunk n_substeps``
#: pairs of float64): 2 GiB; the default (1024 envs) takes 4 MiB.
MAX_VECTOR_NOISE_BYTES = 2 * 2**30

#: A checked current placement ``(field, shift_x, shift_y, symmetry)``.
Placement = tuple[int, float, float, int]


class ConfigPlan(NamedTuple):
    """The config a reset starts episodes with, and what depends on it."""

    config: AUVConfig
    bank: Any
    """The shared current bank for ``config`` (``None`` without currents)."""
    default_mission: np.ndarray | None
    """The make-time mission, validated under ``config`` (``None``: draw random ones)."""


# -- scalars ------------------------------------------------------------------------------
def check_seed(seed: Any, name: str = "seed") -> int | None:
    """``None`` or an integer ``>= 0`` (Python or NumPy; not a bool or a float)."""
    return None if seed is None else check_int(name, seed, 0)


def check_options(options: Any, allowed: Sequence[str]) -> Mapping[str, Any]:
    """``options`` as a mapping with only ``allowed`` keys (``None`` gives ``{}``)."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(
            f"options must be a dict with keys from {list(allowed)} or None; "
            f"got {describe(options)}"
        )
    unknown = sorted((k for k in options if k not in allowed), key=repr)
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; allowed: {list(allowed)}")
    return options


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
    bank = common.bank_for(cfg)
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


# -- actions ------------------------------------------------------------------------------
def _real_array(action: Any, expected: str) -> np.ndarray:
    """``action`` as a float64 array of real numbers (:func:`~auv_gym.validation.as_real_array`),
    else ``ValueError`` naming ``action``."""
    return as_real_array("action", action, f"an array of real numbers of shape {expected}")


def single_action(action: Any) -> float:
    """The single env's control ``u``: one real, finite value, clipped to ``[-1, 1]``.

    Any array-like holding exactly one real number is accepted (shape ``(1,)`` is the
    action space's); strings, bools, ``None`` and complex numbers are refused.
    """
    u: Any = None
    if type(action) is np.ndarray and action.size == 1:
        u = action.item()  # a Python float exactly when the dtype is a float one
    if type(u) is not float:  # anything else takes the slow, checking path
        arr = _real_array(action, "(1,)")
        if arr.size != 1:
            raise ValueError(f"action must hold exactly one value u; got shape {np.shape(action)}")
        u = float(arr.item())
    if not math.isfinite(u):
        raise ValueError(f"action must be finite; got {u!r}")
    return -1.0 if u < -1.0 else (1.0 if u > 1.0 else u)


def vector_actions(actions: Any, num_envs: int) -> np.ndarray:
    """The vector env's controls: shape ``(num_envs, 1)`` (the action space) or
    ``(num_envs,)``, real and finite; returns a new ``(num_envs,)`` float64 array clipped
    to ``[-1, 1]``."""
    expected = f"({num_envs}, 1)"
    arr = actions
    if type(arr) is not np.ndarray or arr.dtype.char not in "fd":  # float32 / float64 fast
        arr = _real_array(actions, expected)
    if arr.shape == (num_envs, 1):
        u = arr[:, 0].astype(np.float64)
    elif arr.shape == (num_envs,):
        u = arr.astype(np.float64)
    else:
        raise ValueError(
            f"action must have shape {expected} (or ({num_envs},)); got shape {arr.shape}"
        )
    if not np.isfinite(u).all():
        raise ValueError(f"action must be finite; got {describe(actions)}")
    np.clip(u, -1.0, 1.0, out=u)
    return u


# -- the vector env's reset ---------------------------------------------------------------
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
    placements: list[Placement] | None = None
    """One current placement per sub-environment (``num_envs``), or ``None`` to draw."""
    width: int = 2
    """Most waypoints of a mission this reset starts (the vector env's buffer width)."""


def check_reset_mask(mask: Any, num_envs: int) -> np.ndarray | None:
    """``None`` or a boolean array of shape ``(num_envs,)``; returns the chosen indices."""
    if mask is None:
        return None
    arr = np.asarray(mask) if not isinstance(mask, (str, bytes)) else None
    if arr is None or arr.dtype.kind != "b" or arr.shape != (num_envs,):
        raise ValueError(
            f"reset_mask must be a boolean array of shape ({num_envs},); got {describe(mask)}"
        )
    return np.flatnonzero(arr)


def check_vector_seeds(seed: Any, num_envs: int) -> list[int | None] | None:
    """``None``; an integer ``s >= 0`` (sub-environment ``i`` gets ``s + i``); or a
    sequence of ``num_envs`` seeds (each an integer ``>= 0`` or ``None``)."""
    if seed is None:
        return None
    if _is_sequence(seed):
        seeds = list(seed)
        if len(seeds) != num_envs:
            raise ValueError(
                f"seed must be an integer or a sequence of {num_envs} seeds; got {len(seeds)}"
            )
        return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]
    try:
        first = check_int("seed", seed, 0)
    except ValueError:
        raise ValueError(
            f"seed must be an integer >= 0 or a sequence of {num_envs} of them; "
            f"got {describe(seed)}"
        ) from None
    return [first + i for i in range(num_envs)]


def check_missions(
    options: Mapping[str, Any], num_envs: int, config: AUVConfig
) -> list[np.ndarray] | None:
    """``options["mission"]`` (one for all) or ``options["missions"]`` (one each), checked
    under ``config``; giving both is an error."""
    one, many = options.get("mission"), options.get("missions")
    if one is not None and many is not None:
        raise ValueError("give either options['mission'] or options['missions'], not both")
    if one is not None:
        return [common.coerce_mission(one, config)] * num_envs
    if many is None:
        return None
    if not _is_sequence(many):
        raise ValueError(
            f"missions must be a sequence of {num_envs} missions; got {describe(many)}"
        )
    if len(many) != num_envs:
        raise ValueError(f"missions must hold {num_envs} missions; got {len(many)}")
    out = []
    for i, m in enumerate(many):
        try:
            out.append(common.coerce_mission(m, config))
        except ValueError as exc:
            raise ValueError(f"missions[{i}]: {exc}") from None
    return out


def _is_sequence(value: Any) -> bool:
    """A list-like (a sequence or an array of at least one dimension), not a string."""
    if isinstance(value, np.ndarray):
        return value.ndim > 0
    return isinstance(value, Sequence) and not isinstance(value, NOT_NUMBERS)


def check_headings(heading: Any, num_envs: int) -> list[float] | None:
    """``None``, one finite heading for all, or a sequence of ``num_envs`` of them."""
    if heading is None:
        return None
    if not _is_sequence(heading):
        return [check_heading(heading)] * num_envs
    items = list(heading)
    if len(items) != num_envs:
        raise ValueError(
            f"heading must be a number or a sequence of {num_envs} numbers; got {len(items)} values"
        )
    return [check_heading(h, f"heading[{i}]") for i, h in enumerate(items)]


def check_placement(value: Any, bank: Any, name: str = "current_placement") -> Placement:
    """One current placement ``(field, shift_x, shift_y, symmetry)``: a field index in
    ``[0, bank size)``, shifts in ``[0, period)``, a D4 element in 0..7 (``bank`` is the
    config's :class:`~auv_gym.currents.CurrentBank`; ``None`` without currents: refused)."""
    if bank is None:
        raise ValueError(f"{name} needs a config with currents (current_model)")
    if not _is_sequence(value) or len(value) != 4:
        raise ValueError(
            f"{name} must be (field, shift_x, shift_y, symmetry); got {describe(value)}"
        )
    field = check_int(f"{name} field", value[0], 0, bank.size - 1)
    shifts = []
    for k, s in ((1, "shift_x"), (2, "shift_y")):
        try:
            v = as_real(f"{name} {s}", value[k])
        except ValueError:
            v = math.nan
        if not (0.0 <= v < bank.period):
            raise ValueError(f"{name} {s} must be in [0, {bank.period}); got {describe(value[k])}")
        shifts.append(float(v))
    sym = check_int(f"{name} symmetry", value[3], 0, 7)
    return (field, shifts[0], shifts[1], sym)


def check_placements(value: Any, num_envs: int, bank: Any) -> list[Placement] | None:
    """``None``, or ``num_envs`` placements, each checked by :func:`check_placement`.
    Only for a config with currents (``bank`` not ``None``)."""
    if value is None:
        return None
    if bank is None:
        raise ValueError("current_placements needs a config with currents (current_model)")
    if not _is_sequence(value) or len(value) != num_envs:
        raise ValueError(
            f"current_placements must be a sequence of {num_envs} placements "
            f"(field, shift_x, shift_y, symmetry); got {describe(value)}"
        )
    return [check_placement(p, bank, f"current_placements[{i}]") for i, p in enumerate(value)]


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
    placement: Placement | None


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
