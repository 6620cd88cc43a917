"""What the single and the vector environment share: spaces, missions, episode starts,
and the per-step bookkeeping (extended observation, current patch, targets reached,
reward, info).

The physics lives in :mod:`auv_gym.dynamics` and :mod:`auv_gym.currents`; reset options and
actions are checked in :mod:`auv_gym.envs.options`. The per-step helpers are written once
for both environments: they use only arithmetic and a backend namespace ``xp``
(:data:`auv_gym.dynamics.SCALAR` on Python floats in the single env, ``NUMPY`` on
``(num_envs,)`` arrays in the vector env), so both compute the same numbers the same way.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from types import SimpleNamespace
from typing import Any, Final, Generic, Literal, NamedTuple, Protocol, TypeAlias, TypedDict, TypeVar

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from auv_gym.config import MAX_COORDINATE, AUVConfig, replace_config
from auv_gym.currents import PLACEMENT_DRAWS, CurrentBank, Placement
from auv_gym.dynamics import NUMPY, world_to_vehicle_frame
from auv_gym.validation import as_real_array

#: A per-step quantity: a Python number in the single env, a ``(num_envs,)`` array in the
#: vector env (one kind throughout a call).
Num = TypeVar("Num", float, np.ndarray)

#: A current as a function of position, ``f(x, y) -> (c_x, c_y)`` on arrays of one shape.
CurrentFunction: TypeAlias = Callable[
    [ArrayLike, ArrayLike], tuple[NDArray[np.float64], NDArray[np.float64]]
]

#: A current sampled at points of one shape (the patch grid), ``f(X, Y) -> (c_x, c_y)``.
PointCurrent: TypeAlias = Callable[
    [np.ndarray, np.ndarray], tuple[NDArray[np.float64], NDArray[np.float64]]
]

#: A placement as plain numbers ``(field, shift_x, shift_y, symmetry)``.
PlacementTuple: TypeAlias = tuple[int, float, float, int]

#: Why an episode ended, as ``info["reason"]`` gives it ("" while it runs). The strings
#: are the ones in shipped result files (JSON, CSV): never change them.
Reason = Literal["", "reached", "lost", "time_limit"]
REASON_RUNNING: Final = ""
REASON_REACHED: Final = "reached"
REASON_LOST: Final = "lost"
REASON_TIME: Final = "time_limit"
#: Every reason, in the order of the vector env's integer codes (0 = running).
REASONS: Final[tuple[Reason, ...]] = (REASON_RUNNING, REASON_REACHED, REASON_LOST, REASON_TIME)

#: Cap of every current component in the observation, in units of ``v``: far above any
#: default strength (at RMS 0.8 v a Gaussian component, std 0.57 v, exceeds it with
#: probability ~1e-69).
CURRENT_OBS_CAP = 10.0

#: Names of the extended observation's components, in order.
EXTENDED_OBS_NAMES = (
    "r",
    "phi",
    "cos_phi",
    "sin_phi",
    "current_forward",
    "current_left",
    "next_forward",
    "next_left",
    "has_next",
    "progress",
    "time_fraction",
)


def observation_space(config: AUVConfig) -> spaces.Box:
    """``(r, phi)``, the extended vector or the extended vector and the current patch (see
    the env docstring), float32: shape ``(2,)``, ``(11,)`` or ``(11 + 2 k^2,)``."""
    r_hi = 2.0 * config.r_max
    if config.obs_mode == "paper":
        low = np.array([0.0, -math.pi], dtype=np.float32)
        high = np.array([r_hi, math.pi], dtype=np.float32)
    else:
        c_hi = CURRENT_OBS_CAP
        n_hi = 2.0 * r_hi / config.v_r
        low = np.array(
            [0.0, -math.pi, -1, -1, -c_hi, -c_hi, -n_hi, -n_hi, 0, 0, 0], dtype=np.float32
        )
        high = np.array([r_hi, math.pi, 1, 1, c_hi, c_hi, n_hi, n_hi, 1, 1, 1], dtype=np.float32)
        if config.obs_mode == "patch":
            cap = np.full(2 * config.patch_size**2, c_hi, dtype=np.float32)
            low, high = np.concatenate((low, -cap)), np.concatenate((high, cap))
    return spaces.Box(low=low, high=high, dtype=np.float32)


def action_space() -> spaces.Box:
    """The control ``u`` in ``[-1, 1]`` (eq. 5)."""
    return spaces.Box(low=-1.0, high=1.0, shape=(1,), dtype=np.float32)


class HasWaypoints(Protocol):
    """A mission object, e.g. :class:`auv_gym.planning.Mission`."""

    @property
    def waypoints(self) -> ArrayLike: ...


def coerce_mission(mission: ArrayLike | HasWaypoints, config: AUVConfig) -> NDArray[np.float64]:
    """Waypoints as a float64 ``(n, 2)`` array; accepts an array-like of real numbers or an
    object with ``.waypoints`` (e.g. :class:`auv_gym.planning.Mission`).

    The first point is the start (``p_1``); at least one target must follow. Every
    coordinate must be finite with ``|coordinate| <=`` :data:`auv_gym.config.MAX_COORDINATE`
    (1e4 map units: there float64 still resolves a step of ``v dt`` to about 9 digits), and
    every leg shorter than ``r_max - delta``, or the vehicle would start a leg already lost.
    """
    points = mission.waypoints if hasattr(mission, "waypoints") else mission
    wp = as_real_array("mission", points, "an (n, 2) array of real waypoint coordinates")
    wp = wp.astype(np.float64)  # a copy: the env keeps it
    if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] < 2:
        raise ValueError(f"mission must have shape (n, 2) with n >= 2; got shape {wp.shape}")
    if not np.all(np.isfinite(wp)):
        raise ValueError("mission waypoints must all be finite")
    if np.abs(wp).max() > MAX_COORDINATE:
        raise ValueError(
            f"mission waypoint coordinates must be in [-{MAX_COORDINATE:g}, "
            f"{MAX_COORDINATE:g}] map units; got one of {np.abs(wp).max():.4g}"
        )
    legs = np.hypot(*np.diff(wp, axis=0).T)
    limit = config.r_max - config.delta
    if np.any(legs >= limit):
        i = int(np.argmax(legs >= limit))
        raise ValueError(
            f"mission leg {i} -> {i + 1} has length {legs[i]:.4g}; every leg must be shorter "
            f"than r_max - delta = {limit:.4g} (else the vehicle starts the leg lost)"
        )
    return wp


def draw_random_mission(rng: np.random.Generator, config: AUVConfig) -> NDArray[np.float64]:
    """A random feasible mission from the origin: ``random_mission_waypoints`` points,
    steps of length ``U[random_mission_min_step, v_r)`` in uniformly random directions.

    Always draws ``2 (n - 1)`` uniforms, whether or not the caller then uses the result,
    so that the draws after it (heading, current placement, noise) do not depend on it.
    """
    n = config.random_mission_waypoints
    u = rng.random((n - 1, 2))
    lo = config.random_mission_min_step
    hi = min(config.v_r, config.r_max - config.delta)
    length = lo + (hi - lo) * u[:, 0]
    angle = 2.0 * math.pi * u[:, 1]
    steps = np.stack([length * np.cos(angle), length * np.sin(angle)], axis=1)
    return np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])


def draw_episode_start(
    rng: np.random.Generator,
    config: AUVConfig,
    mission: NDArray[np.float64] | None,
    heading: float | None,
    bank: CurrentBank | None,
) -> tuple[NDArray[np.float64], float, Placement | None]:
    """The draws that start an episode, in the one fixed order both environments use.

    Always draws, from ``rng``: a random mission, a heading, and a current placement (or
    as many uniforms as a placement takes when ``bank`` is ``None``), whether or not
    ``mission`` / ``heading`` (already validated under ``config``) override them, so the
    noise drawn afterwards depends only on the seed. Returns ``(waypoints, heading,
    placement)``: ``mission`` if given, else the random one; ``placement`` is ``None``
    without currents.
    """
    random_mission = draw_random_mission(rng, config)
    drawn_heading = float(rng.uniform(-math.pi, math.pi))
    if bank is not None:
        placement = bank.draw_placement(rng)
    else:  # same draws as a placement: runs with and without currents share their noise
        rng.random(PLACEMENT_DRAWS)
        placement = None
    waypoints = random_mission if mission is None else mission
    return waypoints, drawn_heading if heading is None else heading, placement


def placement_function(bank: CurrentBank, placement: PlacementTuple) -> CurrentFunction:
    """``f(x, y) = bank.placement_velocity(placement, x, y)`` for one fixed placement: the
    episode current on arrays (or scalars) of one shape, map units per time."""
    fixed = Placement(*placement)

    def current(x: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return bank.placement_velocity(fixed, x, y)

    return current


def max_steps(config: AUVConfig, n_waypoints: int) -> int:
    """Steps before truncation: ``ceil(mission_time_limit / dt)`` (at least 1)."""
    return max(1, math.ceil(config.mission_time_limit(n_waypoints) / config.dt - 1e-9))


# -- per-step bookkeeping (both environments) ---------------------------------------------
class WorldState(NamedTuple):
    """The vehicle's world-frame state, for privileged agents (not part of the observation).

    ``x``, ``y`` (map units) and ``heading`` (rad, wrapped to ``[-pi, pi)``) are float
    arrays, ``target`` the index of the current target waypoint into the mission
    (``1 .. n - 1``; ``0`` is the start). The vector env gives arrays of shape
    ``(num_envs,)``; the single env 0-d arrays (``float(state.x)`` works).
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    heading: NDArray[np.float64]
    target: int | NDArray[np.int64]


def targets_reached(reached: Num, k: Num, n_waypoints: Num) -> Num:
    """Targets reached so far: ``k - 1`` while the target is waypoint ``k``, all
    ``n - 1`` once the last is reached (``reached`` true). Scalars or arrays."""
    return k - 1 + reached * (n_waypoints - k)


def extended_features(
    theta: Num,
    current: tuple[Num, Num],
    to_next: tuple[Num, Num],
    has_next: Num,
    progress: tuple[Num, Num],
    time: tuple[Num, Num],
    *,
    v: float,
    v_r: float,
    xp: SimpleNamespace,
) -> tuple[Num, ...]:
    """Components 4-10 of the extended observation (see the env docstring).

    ``current = (c_x, c_y)`` world frame; ``to_next = (dx, dy)`` from the vehicle to the
    waypoint after the target (any finite value when there is none); ``has_next`` 1.0 or
    0.0; ``progress = (targets reached, targets)``; ``time = (steps, max steps)``. Returns
    ``(current forward, current left, next forward, next left, has_next, progress,
    time fraction)``: the current in units of ``v`` and the next waypoint in units of
    ``v_r``, both in the vehicle frame (:func:`auv_gym.dynamics.world_to_vehicle_frame`),
    the next waypoint zeroed without one. The caller clips to the observation space.
    """
    cf, cl = world_to_vehicle_frame(current[0], current[1], theta, xp=xp)
    nf, nl = world_to_vehicle_frame(to_next[0], to_next[1], theta, xp=xp)
    scale = has_next / v_r
    return (
        cf / v,
        cl / v,
        nf * scale,
        nl * scale,
        has_next,
        progress[0] / progress[1],
        time[0] / time[1],
    )


def patch_offsets(config: AUVConfig) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The patch grid in the vehicle frame: ``(forward, left)`` offsets, each ``(k^2,)``.

    Point ``i k + j`` (``i, j`` in ``0 .. k - 1``) sits at ``((i - (k - 1)/2) s, (j - (k -
    1)/2) s)``: ``i`` runs from behind to ahead of the vehicle, ``j`` from its right to its
    left (``k = patch_size``, ``s = patch_spacing``).
    """
    k, s = config.patch_size, config.patch_spacing
    a = (np.arange(k, dtype=np.float64) - (k - 1) / 2) * s
    forward, left = np.meshgrid(a, a, indexing="ij")
    return forward.ravel(), left.ravel()


def patch_features(
    current_at: PointCurrent | None,
    x: Num,
    y: Num,
    theta: Num,
    offsets: tuple[NDArray[np.float64], NDArray[np.float64]],
    *,
    v: float,
    xp: SimpleNamespace = NUMPY,
) -> NDArray[np.float64]:
    """The egocentric current patch, in units of ``v``, vehicle frame: ``(..., 2 k^2)``.

    ``x``, ``y``, ``theta`` broadcast against the ``(k^2,)`` offsets (scalars in the single
    env, ``(num_envs, 1)`` columns in the vector env). Grid point ``m`` lies at ``p + f_m
    e_f + l_m e_l`` with ``e_f = (cos theta, sin theta)``, ``e_l = (-sin theta, cos theta)``;
    ``current_at(X, Y)`` gives the world current there (same shapes), which is rotated into
    the vehicle frame like the local current (:func:`auv_gym.dynamics.world_to_vehicle_frame`).
    Entries ``2 m`` and ``2 m + 1`` are point ``m``'s (forward, left) components; zeros
    without a current (``current_at`` ``None``). The caller clips to the observation space.
    """
    fwd, left = offsets
    c, s = xp.cos(theta), xp.sin(theta)
    px: np.ndarray = x + fwd * c - left * s
    py: np.ndarray = y + fwd * s + left * c
    if current_at is None:
        return np.zeros((*np.shape(px)[:-1], 2 * fwd.size))
    cx, cy = current_at(px, py)
    cf, cl = world_to_vehicle_frame(cx, cy, theta, xp=xp)
    out = np.stack((cf, cl), axis=-1) / v
    return out.reshape(*out.shape[:-2], 2 * fwd.size)


def step_reward(u: Num, lost: Num, config: AUVConfig) -> tuple[float, Num, Num]:
    """``(reward_time, reward_control, reward_boundary)`` of one step: ``-dt``,
    ``-epsilon u^2 dt`` (eq. 9) and ``-boundary_penalty`` if the step was lost (eq. 23)."""
    dt = config.dt
    return -dt, -config.epsilon * dt * u * u, 0.0 - config.boundary_penalty * lost


def failure_reward(config: AUVConfig, failed: Any, paid: Any, base: Any, n_waypoints: Any) -> Any:
    """The ``failure_charge`` term of a step: where the step ends a failed episode (lost or
    time limit) and the option is on, ``-failure_cost(n) - paid - base``, else 0. ``paid``
    is the sum of the episode's earlier rewards, ``base`` this step's other terms, so the
    episode's rewards sum to ``-failure_cost(n)`` (docs/MODEL.md §4). Python numbers in
    the single env, ``(num_envs,)`` arrays (``n_waypoints`` per sub-env) in the vector env."""
    if np.ndim(failed) == 0:
        if not (config.failure_charge and failed):
            return 0.0
        return -config.failure_cost(int(n_waypoints)) - paid - base
    out = np.zeros(np.shape(failed))
    if config.failure_charge:
        idx = np.flatnonzero(failed)
        charge = np.array([config.failure_cost(int(m)) for m in n_waypoints[idx]])
        out[idx] = -charge - paid[idx] - base[idx]
    return out


class StepInfo(TypedDict, Generic[Num]):
    """The ``info`` keys both environments give: ``StepInfo[float]`` in the single env,
    ``StepInfo[np.ndarray]`` (``(num_envs,)`` arrays; ``reason`` an object array of
    :data:`Reason`) in the vector env."""

    waypoint_index: Num
    waypoints_reached: Num
    heading: Num
    time: Num
    reward_time: Num
    reward_control: Num
    reward_boundary: Num
    reward_failure: Num
    reason: Reason | np.ndarray


def step_info(
    k: Num,
    reached: Num,
    heading: Num,
    time: Num,
    r_time: Num,
    r_control: Num,
    r_boundary: Num,
    r_failure: Num,
    reason: Reason | np.ndarray,
) -> StepInfo[Num]:
    """The ``info`` of a reset or step, less the position (the single env adds
    ``"position": (x, y)``, the vector env ``"x"`` and ``"y"``): target index, targets
    reached, heading, time, the four reward terms and the end reason."""
    return {
        "waypoint_index": k,
        "waypoints_reached": reached,
        "heading": heading,
        "time": time,
        "reward_time": r_time,
        "reward_control": r_control,
        "reward_boundary": r_boundary,
        "reward_failure": r_failure,
        "reason": reason,
    }


def config_from_kwargs(config: AUVConfig | None, kwargs: Mapping[str, object]) -> AUVConfig:
    """``config`` (default :class:`AUVConfig`) with the ``gym.make`` keyword overrides."""
    base = AUVConfig() if config is None else config
    if not isinstance(base, AUVConfig):
        raise ValueError(f"config must be an AUVConfig; got {type(base).__name__}")
    return replace_config(base, dict(kwargs)) if kwargs else base
