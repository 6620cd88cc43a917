"""Checks of the waypoint envs' reset options, seeds and actions, one value at a time.

Every function here is pure: it checks and converts its input, or raises ``ValueError``
naming the option (``"action"``, ``"seed"``, ``"heading"``, ``"mission"``, ``"missions"``,
``"reset_mask"``, ``"current_placement(s)"``, ``"config"`` or an
:class:`~auv_gym.config.AUVConfig` field), and changes no environment state.
:mod:`auv_gym.envs.reset_plan` combines them into the plan a ``reset`` commits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from auv_gym.config import AUVConfig, replace_config
from auv_gym.currents import CurrentBank
from auv_gym.envs import common
from auv_gym.envs.common import PlacementTuple
from auv_gym.validation import NOT_NUMBERS, as_real, as_real_array, check_int, describe

#: Options the single env's ``reset`` understands.
RESET_OPTIONS = ("mission", "heading", "config", "current_placement")

#: Options the vector env's ``reset`` understands.
VECTOR_RESET_OPTIONS = (
    "mission", "missions", "heading", "config", "reset_mask", "current_placements",
)  # fmt: skip

#: Config fields that change the spaces and so may only be set at ``make`` time.
MAKE_ONLY_FIELDS = ("obs_mode", "patch_size")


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


def check_heading(heading: Any, name: str = "heading") -> float:
    """A finite start heading in radians (a real number; strings and bools are refused)."""
    try:
        h = as_real(name, heading)
    except ValueError:
        h = math.nan
    if not math.isfinite(h):
        raise ValueError(f"{name} must be a finite angle in radians; got {describe(heading)}")
    return h


def episode_config(
    base: AUVConfig, current: AUVConfig, options: Mapping[str, Any] | None
) -> AUVConfig:
    """The config a reset starts episodes with.

    ``options["config"]`` (AUVConfig overrides) is applied to the make-time ``base``; with
    no ``"config"`` option the ``current`` config stays in force (so an override lasts until
    the next reset that passes ``"config"``; ``"config": {}`` restores ``base``).
    """
    if not options or options.get("config") is None:
        return current
    overrides = options["config"]
    if not isinstance(overrides, Mapping):
        raise ValueError(
            f"options['config'] must be a mapping of AUVConfig fields; got {describe(overrides)}"
        )
    fixed = [k for k in MAKE_ONLY_FIELDS if k in overrides and not _same(overrides[k], base, k)]
    if fixed:
        raise ValueError(
            f"options['config'] sets {fixed}, which change the observation space and can only "
            "be set at make time"
        )
    return replace_config(base, dict(overrides)) if overrides else base


def _same(value: Any, base: AUVConfig, name: str) -> bool:
    """Whether an override of a make-only field keeps ``base``'s value (then it is
    allowed; the config's own check still runs on it)."""
    try:
        return type(value) is not bool and bool(value == getattr(base, name))
    except (TypeError, ValueError):  # e.g. an array: ambiguous truth value
        return False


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


# -- the vector env's options -------------------------------------------------------------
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
    if is_sequence(seed):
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
    if not is_sequence(many):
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


def is_sequence(value: Any) -> bool:
    """A list-like (a sequence or an array of at least one dimension), not a string."""
    if isinstance(value, np.ndarray):
        return value.ndim > 0
    return isinstance(value, Sequence) and not isinstance(value, NOT_NUMBERS)


def check_headings(heading: Any, num_envs: int) -> list[float] | None:
    """``None``, one finite heading for all, or a sequence of ``num_envs`` of them."""
    if heading is None:
        return None
    if not is_sequence(heading):
        return [check_heading(heading)] * num_envs
    items = list(heading)
    if len(items) != num_envs:
        raise ValueError(
            f"heading must be a number or a sequence of {num_envs} numbers; got {len(items)} values"
        )
    return [check_heading(h, f"heading[{i}]") for i, h in enumerate(items)]


def check_placement(
    value: Any, bank: CurrentBank | None, name: str = "current_placement"
) -> PlacementTuple:
    """One current placement ``(field, shift_x, shift_y, symmetry)``: a field index in
    ``[0, bank size)``, shifts in ``[0, period)``, a D4 element in 0..7 (``bank`` is the
    config's :class:`~auv_gym.currents.CurrentBank`; ``None`` without currents: refused)."""
    if bank is None:
        raise ValueError(f"{name} needs a config with currents (current_model)")
    if not is_sequence(value) or len(value) != 4:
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


def check_placements(
    value: Any, num_envs: int, bank: CurrentBank | None
) -> list[PlacementTuple] | None:
    """``None``, or ``num_envs`` placements, each checked by :func:`check_placement`.
    Only for a config with currents (``bank`` not ``None``)."""
    if value is None:
        return None
    if bank is None:
        raise ValueError("current_placements needs a config with currents (current_model)")
    if not is_sequence(value) or len(value) != num_envs:
        raise ValueError(
            f"current_placements must be a sequence of {num_envs} placements "
            f"(field, shift_x, shift_y, symmetry); got {describe(value)}"
        )
    return [check_placement(p, bank, f"current_placements[{i}]") for i, p in enumerate(value)]
