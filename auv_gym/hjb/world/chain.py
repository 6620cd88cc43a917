"""Grid and Kushner–Dupuis chain of the world-frame leg problem (docs/MODEL.md §5).

See :mod:`auv_gym.hjb.world.solver` for the model and the choices; this module builds a leg's
grid (target on a node, fixed-node mask, node currents), the chain's transition
probabilities and the arguments of the kernels in :mod:`auv_gym.hjb.world.kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from auv_gym.dynamics import relative_coordinates
from auv_gym.hjb.bounds import residual_excess, sup_error_bound
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.world import kernels as kern
from auv_gym.validation import as_real, check_int, check_range, describe

CurrentFn = Callable[[np.ndarray, np.ndarray], tuple[Any, Any]]

#: Largest grid accepted (nodes), a guard against a mistyped ``h``.
MAX_NODES = 50_000_000


class WorldTransitions(NamedTuple):
    """Probabilities of the chain's moves and its time step; arrays of one shape.

    ``x_plus`` ... ``theta_minus`` move to ``x +- h``, ``y +- h``, ``theta +- h_theta``;
    ``stay`` is the self-loop (0 for the chain's own form); ``dt`` the time step.
    """

    x_plus: np.ndarray
    x_minus: np.ndarray
    y_plus: np.ndarray
    y_minus: np.ndarray
    theta_plus: np.ndarray
    theta_minus: np.ndarray
    stay: np.ndarray
    dt: np.ndarray


def world_transitions(
    config: HJBConfig,
    h: float,
    n_theta: int,
    theta: Any,
    u: Any,
    current_x: Any = 0.0,
    current_y: Any = 0.0,
    *,
    constant_q: bool = False,
) -> WorldTransitions:
    """The chain's transition probabilities at heading ``theta`` under control ``u``.

    ``current_x``, ``current_y`` is the current at the node; all arguments broadcast.
    ``constant_q=False`` gives the Kushner–Dupuis chain (``dt = 1 / Q(s, u)``, no
    self-loop), ``True`` its constant-Q form (``dt = 1 / Q(s, 1)``, self-loop
    ``1 - Q(s, u) / Q(s, 1)``); the solver uses both (see the module docstring).
    """
    th, uu, cx, cy = np.broadcast_arrays(
        *(np.asarray(a, dtype=np.float64) for a in (theta, u, current_x, current_y))
    )
    bx = config.v * np.cos(th) + cx
    by = config.v * np.sin(th) + cy
    bt = uu / config.rho_min
    h_t = 2.0 * math.pi / n_theta
    d = 0.5 * config.sigma**2 / h**2
    q0 = 4.0 * d + (np.abs(bx) + np.abs(by)) / h
    q = q0 + np.abs(bt) / h_t
    qbar = q0 + 1.0 / (config.rho_min * h_t) if constant_q else q
    inv = 1.0 / qbar
    return WorldTransitions(
        x_plus=(d + np.maximum(bx, 0.0) / h) * inv,
        x_minus=(d + np.maximum(-bx, 0.0) / h) * inv,
        y_plus=(d + np.maximum(by, 0.0) / h) * inv,
        y_minus=(d + np.maximum(-by, 0.0) / h) * inv,
        theta_plus=np.maximum(bt, 0.0) / h_t * inv,
        theta_minus=np.maximum(-bt, 0.0) / h_t * inv,
        stay=1.0 - q * inv,
        dt=inv,
    )


class LegGrid(NamedTuple):
    """Nodes and node data of one leg's grid (shapes ``(nx,)``, ``(ny,)``, ``(nx, ny)``)."""

    xs: np.ndarray
    ys: np.ndarray
    thetas: np.ndarray
    fixed: np.ndarray
    cx: np.ndarray
    cy: np.ndarray


def check_point(name: str, p: Any) -> np.ndarray:
    """``p`` as a float64 ``(x, y)`` array; a ``ValueError`` naming ``name`` unless it is
    a finite pair."""
    arr = np.asarray(p, dtype=np.float64)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite (x, y) point; got {p!r}")
    return arr


def check_handover(config: HJBConfig, handover: Any) -> float:
    """``handover`` as a float, a finite number in ``[delta, r_max / 2]``: a solve's
    argument and a loaded leg file's field alike (the ball must lie well inside the disc).
    NumPy scalars are accepted (:func:`auv_gym.validation.as_real`)."""
    try:
        x = as_real("handover", handover)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise ValueError(f"handover must be None or a finite number; got {describe(handover)}")
    hi = 0.5 * config.r_max
    if not config.delta <= x <= hi:
        raise ValueError(
            f"handover must be in [delta = {config.delta:g}, r_max / 2 = {hi:g}]; "
            f"got {describe(handover)}"
        )
    return x


def check_resolution(
    config: HJBConfig, margin: Any, h: Any, n_theta: Any, handover: Any = None
) -> tuple[float, float, int, float | None]:
    """``(margin, h, n_theta, handover)`` checked and coerced to Python numbers (NumPy
    scalars accepted): ``h`` in ``(0, delta]``, ``margin >= handover (or delta) + 2 h``,
    ``n_theta`` even ``>= 8``, ``handover`` as :func:`check_handover` (``None`` kept)."""
    h = check_range("h", h, 0.0, config.delta, lo_open=True, hi_label="delta")
    ball = config.delta
    if handover is not None:
        handover = ball = check_handover(config, handover)
    margin = check_range("margin", margin)
    if margin < ball + 2.0 * h:
        raise ValueError(
            f"margin must be >= {'handover' if ball > config.delta else 'delta'} + 2 h = "
            f"{ball + 2.0 * h:g} (the target ball inside the box); got {margin!r}"
        )
    n_theta = check_int("n_theta", n_theta, 8, even=True)
    return margin, h, n_theta, handover


def leg_grid(
    config: HJBConfig,
    start: Any,
    target: Any,
    current: CurrentFn | None,
    margin: float,
    h: float,
    n_theta: int,
    handover: float | None = None,
) -> LegGrid:
    """The box grid of a leg (target on a node), its fixed-node mask and node currents.

    Fixed nodes: ``TARGET`` within ``handover`` (default ``delta``) of the target, ``EDGE``
    on the box's edge and at distance ``>= r_max`` from the target (the env's own edge).
    """
    s, t = check_point("start", start), check_point("target", target)
    # The box around the leg, widened by margin, but never beyond the r_max disc around
    # the target (the env's own edge: a vehicle at r >= r_max is lost), plus one node.
    lo = np.maximum(np.minimum(s, t) - margin, t - config.r_max - h)
    hi = np.minimum(np.maximum(s, t) + margin, t + config.r_max + h)
    if float(np.max(hi - lo)) / h > MAX_NODES:  # also an overflow to inf below
        raise ValueError(
            f"the grid would have over {MAX_NODES} nodes ({float(np.max(hi - lo)) / h:.3g} "
            "along one axis); increase h"
        )
    ends = [
        (math.floor((lo[ax] - t[ax]) / h + 1e-9), math.ceil((hi[ax] - t[ax]) / h - 1e-9))
        for ax in range(2)
    ]
    # The node count from the index ranges, before any axis is built.
    nodes = math.prod(i_hi - i_lo + 1 for i_lo, i_hi in ends) * n_theta
    if nodes > MAX_NODES:
        raise ValueError(f"the grid would have {nodes} nodes (> {MAX_NODES}); increase h")
    xs, ys = (t[ax] + h * np.arange(a, b + 1, dtype=np.float64) for ax, (a, b) in enumerate(ends))
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    fixed = np.zeros(gx.shape, dtype=np.int8)
    dist = np.hypot(gx - t[0], gy - t[1])
    ball = config.delta if handover is None else float(handover)
    fixed[dist <= ball * (1.0 + 1e-12)] = kern.TARGET
    fixed[dist >= config.r_max] = kern.EDGE
    fixed[[0, -1], :] = kern.EDGE
    fixed[:, [0, -1]] = kern.EDGE
    if current is None:
        cx = np.zeros(gx.shape)
        cy = np.zeros(gx.shape)
    else:
        cx, cy = _evaluate_current(current, gx, gy)
    thetas = -math.pi + (2.0 * math.pi / n_theta) * np.arange(n_theta, dtype=np.float64)
    return LegGrid(xs, ys, thetas, fixed, cx, cy)


def _evaluate_current(
    current: CurrentFn, gx: np.ndarray, gy: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    if not callable(current):
        raise TypeError(
            f"current must be None or a callable f(x, y) -> (cx, cy); got {type(current).__name__}"
        )
    out = current(gx, gy)
    try:
        cx, cy = (
            np.ascontiguousarray(np.broadcast_to(np.asarray(c, dtype=np.float64), gx.shape))
            for c in out
        )
    except (TypeError, ValueError) as exc:
        raise ValueError(f"current(x, y) must return two arrays of the shape of x; {exc}") from None
    if not (np.all(np.isfinite(cx)) and np.all(np.isfinite(cy))):
        raise ValueError("current(x, y) returned non-finite values on the leg's box")
    return cx, cy


def kernel_args(config: HJBConfig, grid: LegGrid, h: float) -> tuple[Any, ...]:
    """Positional arguments after ``value`` shared by the kernels of
    :mod:`auv_gym.hjb.world.kernels`."""
    n_theta = grid.thetas.size
    h_t = 2.0 * math.pi / n_theta
    return (
        grid.fixed,
        grid.cx,
        grid.cy,
        np.cos(grid.thetas),
        np.sin(grid.thetas),
        float(config.v),
        0.5 * config.sigma**2 / h**2,
        1.0 / h,
        1.0 / (config.rho_min * h_t),
        float(config.epsilon),
    )


def leg_error_bound(value: np.ndarray, args: tuple[Any, ...], residual: float) -> float:
    """A proven bound on ``max |V - V*|`` over the free nodes of a leg's table, from its
    Bellman residual ``max |min_u T_u V - V|``
    (:func:`auv_gym.hjb.world.kernels.residual_and_control`).

    A step costs ``(1 + eps u^2) / D(u) >= 1 / max (Q0 + a)`` (the time step of the chain,
    running cost at least 1); :func:`auv_gym.hjb.bounds.residual_excess` and
    :func:`auv_gym.hjb.bounds.sup_error_bound` turn the residual into the bound (about
    ``residual * V / c_min``, ``V / c_min`` bounding the expected steps to absorption).
    """
    fixed, cx, cy, cos_t, sin_t, v, d, inv_h, a = args[:9]
    free = fixed == kern.FREE
    if not np.any(free):
        return 0.0
    q_max = max(
        float(np.max(np.abs(v * c + cx[free]) + np.abs(v * s + cy[free])))
        for c, s in zip(cos_t, sin_t, strict=True)
    )
    c_min = 1.0 / (4.0 * d + q_max * inv_h + a)
    free_values = value[:, free]
    upper = residual_excess(free_values, residual, c_min)
    return sup_error_bound(free_values, upper, residual, c_min)


def initial_value(
    config: HJBConfig,
    grid: LegGrid,
    guess: np.ndarray | None = None,
    terminal: np.ndarray | None = None,
) -> np.ndarray:
    """``(n_theta, nx, ny)`` start: ``guess`` (or 0) at free nodes; at fixed ones the
    penalty on the edge and in the target ball 0, or ``terminal`` (same shape: the values
    handed over to, :func:`handover_values`)."""
    shape = (grid.thetas.size, grid.xs.size, grid.ys.size)
    value = np.zeros(shape) if guess is None else np.array(guess, dtype=np.float64)
    ball = grid.fixed == kern.TARGET
    value[:, ball] = 0.0 if terminal is None else terminal[:, ball]
    value[:, grid.fixed == kern.EDGE] = config.boundary_penalty
    return value


def handover_values(blind: Any, grid: LegGrid, target: np.ndarray) -> np.ndarray:
    """``(n_theta, nx, ny)``: at the grid's target-ball nodes the relative-coordinate value
    ``blind.value_at(r, phi)`` (:func:`auv_gym.dynamics.relative_coordinates` of each
    node and heading to ``target``; 0 within ``delta``), elsewhere 0."""
    out = np.zeros((grid.thetas.size, grid.xs.size, grid.ys.size))
    ii, jj = np.nonzero(grid.fixed == kern.TARGET)
    shape = (grid.thetas.size, ii.size)
    r, phi = relative_coordinates(
        np.broadcast_to(grid.xs[ii], shape), np.broadcast_to(grid.ys[jj], shape),
        np.broadcast_to(grid.thetas[:, None], shape), float(target[0]), float(target[1]),
    )  # fmt: skip
    vals = blind.value_at(r, phi)
    vals[r <= blind.config.delta * (1.0 + 1e-12)] = 0.0
    out[:, ii, jj] = vals
    return out
