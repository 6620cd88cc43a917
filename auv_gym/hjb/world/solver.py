"""The world-frame leg solver (docs/MODEL.md §5): :func:`solve_leg` solves one leg's
HJB in a known current by characteristic-ordered Gauss–Seidel sweeps, coarse to fine,
with the relative value inside the handover radius; :func:`reference_solve` is the plain
value iteration it is checked against, and :func:`leg_feedback` the feedback it defines.
The model, the chain, the defaults and their measurements are in docs/MODEL.md §5.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from auv_gym.config import PHYSICS_FIELDS
from auv_gym.dynamics import relative_coordinates
from auv_gym.hjb.relative.cache import load_or_solve
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.world import kernels as world_kernels
from auv_gym.hjb.world.chain import (
    CurrentFn,
    LegGrid,
    check_point,
    check_resolution,
    handover_values,
    initial_value,
    kernel_args,
    leg_error_bound,
    leg_grid,
)
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.validation import check_int, check_range

kern: Any = world_kernels  # numba dispatchers: untyped for mypy

DEFAULT_H = 0.025
DEFAULT_N_THETA = 64
DEFAULT_MARGIN = 0.5
#: ``margin=None``: ``max(DEFAULT_MARGIN, MARGIN_PER_SIGMA * sigma)`` (0.5 at the paper's
#: sigma = 0.05, 2.5 at sigma = 0.25), the box never reaching beyond the r_max disc.
MARGIN_PER_SIGMA = 10.0
#: ``handover=None``: ``max(delta, HANDOVER_PER_LENGTH * sigma^2 / v)``, in units of the
#: diffusion length ``sigma^2 / v`` (below it the noise, not the drift, moves the vehicle).
HANDOVER_PER_LENGTH = 1.0
#: ``h=None``: ``DEFAULT_H``, or ``DIFFUSIVE_H`` where the noise dominates on the scale of
#: the current (``sigma^2 / v > DIFFUSIVE_LENGTH``; see :func:`default_h`).
DIFFUSIVE_H = 0.05
DIFFUSIVE_LENGTH = 0.1
DEFAULT_TOL = 1e-6
#: Coarse-to-fine: coarser grids are used while their step stays at most this.
COARSE_H = 0.1
#: Tolerance of the coarse grids (their solutions only start the next grid).
COARSE_TOL = 1e-3
#: Part of the cache key: bump when the solver's output can change for the same inputs.
WORLD_SOLVER_REVISION = 2


def default_margin(config: HJBConfig) -> float:
    """The box margin used when ``margin=None``: ``max(DEFAULT_MARGIN, MARGIN_PER_SIGMA *
    sigma)`` (the box is clipped to the ``r_max`` disc around the target anyway)."""
    return max(DEFAULT_MARGIN, MARGIN_PER_SIGMA * float(config.sigma))


def default_h(config: HJBConfig) -> float:
    """The grid step used when ``h=None``: ``DEFAULT_H`` (0.025, a quarter of the current's
    length scale), or ``DIFFUSIVE_H`` (0.05) when the diffusion length ``sigma^2 / v``
    exceeds ``DIFFUSIVE_LENGTH`` (0.1, the current's length scale; 0.42 at ``sigma =
    0.25``): there the noise smooths the value over more than the current's scale, the
    box is the whole ``r_max`` disc (:func:`default_margin`), and the finer grid would
    cost ~30 times more (4 times the nodes, about 8 times the sweeps)."""
    length = float(config.sigma) ** 2 / float(config.v)
    return DIFFUSIVE_H if length > DIFFUSIVE_LENGTH else DEFAULT_H


def default_handover(config: HJBConfig) -> float:
    """The handover radius used when ``handover=None``: ``max(delta, HANDOVER_PER_LENGTH
    * sigma^2 / v)``, at most ``r_max / 2``; ``delta`` (no handover) at the paper's
    ``sigma = 0.05``."""
    length = float(config.sigma) ** 2 / float(config.v)
    return min(0.5 * config.r_max, max(config.delta, HANDOVER_PER_LENGTH * length))


def _blind_for(config: HJBConfig, blind: Any) -> Any:
    """The relative-coordinate solution handed over to: ``blind``, or the cached one."""
    if blind is None:
        return load_or_solve(config)
    if blind.config.physics() != config.physics():
        raise ValueError(f"blind must be the HJBSolution of the leg's physics ({PHYSICS_FIELDS})")
    return blind


def _iterate(
    value: np.ndarray,
    args: tuple[Any, ...],
    tol: float,
    max_sweeps: int,
    report: Callable[[str], None] | None,
    label: str,
) -> list[float]:
    history: list[float] = []
    t0 = time.perf_counter()
    for n in range(1, max_sweeps + 1):
        change = kern.sweep(value, *args, n % 2 == 1)
        history.append(change)
        if report is not None and (change < tol or n % 50 == 0):
            report(f"{label}: sweep {n}, change {change:.3e}, {time.perf_counter() - t0:.1f} s")
        if change < tol:
            return history
    raise RuntimeError(
        f"{label} did not reach tol={tol:g} in {max_sweeps} sweeps (last change {history[-1]:.3e})"
    )


def _levels(h: float, n_theta: int, coarse: bool) -> list[tuple[float, int]]:
    """``(h, n_theta)`` of the grids to solve, coarse to fine."""
    out = [(h, n_theta)]
    while (
        coarse and out[-1][0] * 2.0 <= COARSE_H + 1e-12 and out[-1][1] % 2 == 0 and out[-1][1] >= 32
    ):
        out.append((out[-1][0] * 2.0, out[-1][1] // 2))
    return out[::-1]


def solve_leg(
    config: HJBConfig,
    start: Any,
    target: Any,
    current: CurrentFn | None = None,
    *,
    margin: float | None = None,
    h: float | None = None,
    n_theta: int = DEFAULT_N_THETA,
    tol: float = DEFAULT_TOL,
    handover: float | None = None,
    blind: Any = None,
    coarse_to_fine: bool = True,
    max_sweeps: int = 100_000,
    current_key: str | None = None,
    progress: bool | Callable[[str], None] = False,
) -> LegSolution:
    """Solve the world-frame chain for the leg ``start -> target`` (module docstring).

    ``current`` is ``None`` or a callable ``current(x, y) -> (cx, cy)`` on arrays of one
    shape, map units per time; it is evaluated once on the grid's nodes. ``current_key``
    is stored in the solution (``"none"`` without current, ``"unkeyed"`` by default with
    one). ``margin=None``: :func:`default_margin`; ``handover=None``:
    :func:`default_handover`. With a handover radius above ``delta`` the nodes within it
    hold the relative-coordinate value of ``blind`` (the :class:`auv_gym.hjb.HJBSolution`
    of the same physics; default: the cached one, :func:`auv_gym.hjb.load_or_solve`), and
    the feedback there is ``blind``'s (:func:`leg_feedback`). Returns a
    :class:`~auv_gym.hjb.world.solution.LegSolution` with tables of shape ``(n_theta, nx,
    ny)``. ``h=None``: :func:`default_h`.
    """
    if not isinstance(config, HJBConfig):
        raise TypeError(f"config must be an HJBConfig; got {type(config).__name__}")
    margin = default_margin(config) if margin is None else margin
    handover = default_handover(config) if handover is None else handover
    h = default_h(config) if h is None else h
    margin, h, n_theta, handover = check_resolution(config, margin, h, n_theta, handover)
    assert handover is not None
    blind = _blind_for(config, blind) if handover > config.delta else None
    tol = check_range("tol", tol, 0.0, None, lo_open=True)
    max_sweeps = check_int("max_sweeps", max_sweeps, 1)
    report = (
        (progress if callable(progress) else (lambda m: print(m, file=sys.stderr, flush=True)))
        if progress
        else None
    )
    key = ("none" if current is None else "unkeyed") if current_key is None else str(current_key)
    t0 = time.perf_counter()
    s, t = check_point("start", start), check_point("target", target)
    previous: LegSolution | None = None
    levels = _levels(float(h), n_theta, coarse_to_fine)
    for n_level, (h_l, nt_l) in enumerate(levels, start=1):
        grid = leg_grid(config, s, t, current, margin, h_l, nt_l, handover)
        level_tol = tol if n_level == len(levels) else max(tol, COARSE_TOL)
        terminal = None if blind is None else handover_values(blind, grid, t)
        previous = _solve_level(
            config, grid, (s, t, key, float(margin), float(h_l), float(handover)), previous,
            level_tol, max_sweeps, report, t0, terminal,
        )  # fmt: skip
    assert previous is not None
    return previous


def _solve_level(
    config: HJBConfig,
    grid: LegGrid,
    leg: tuple[np.ndarray, np.ndarray, str, float, float, float],
    previous: LegSolution | None,
    tol: float,
    max_sweeps: int,
    report: Callable[[str], None] | None,
    t0: float,
    terminal: np.ndarray | None = None,
) -> LegSolution:
    """Solve one grid of the coarse-to-fine sequence, starting from ``previous``'s value."""
    start, target, key, margin, h, handover = leg
    guess = None
    if previous is not None:
        gt, gx, gy = np.meshgrid(grid.thetas, grid.xs, grid.ys, indexing="ij")
        guess = previous.value_at(gx, gy, gt)
    value = initial_value(config, grid, guess, terminal)
    args = kernel_args(config, grid, h)
    label = f"solve_leg h={h:g} n_theta={grid.thetas.size}"
    history = _iterate(value, args, tol, max_sweeps, report, label)
    control = np.empty_like(value)
    residual = kern.residual_and_control(value, *args, control)
    return LegSolution(
        config=config,
        start=start,
        target=target,
        current_key=key,
        margin=margin,
        h=h,
        n_theta=grid.thetas.size,
        xs=grid.xs,
        ys=grid.ys,
        thetas=grid.thetas,
        value=value,
        control=control,
        tol=float(tol),
        sweeps=len(history),
        total_sweeps=len(history) + (0 if previous is None else previous.total_sweeps),
        levels=1 if previous is None else previous.levels + 1,
        change=history[-1],
        residual=float(residual),
        error_bound=leg_error_bound(value, args, float(residual)),
        wall_time=time.perf_counter() - t0,
        history=np.asarray(history, dtype=np.float64),
        handover=handover,
    )


def leg_feedback(leg: LegSolution, blind: Any = None) -> Callable[..., np.ndarray]:
    """The leg's feedback ``u(x, y, theta)`` on arrays: the table's control, and within
    ``leg.handover`` of the target (when it hands over) the relative-coordinate feedback
    ``blind.control_at(r, phi)`` of the values the table was solved with (``blind``:
    default the cached :class:`auv_gym.hjb.HJBSolution` of the leg's physics)."""
    if not leg.hands_over:
        return leg.control_at
    rel = _blind_for(leg.config, blind)
    radius = float(leg.handover)  # type: ignore[arg-type]
    tx, ty = float(leg.target[0]), float(leg.target[1])

    def feedback(x: Any, y: Any, theta: Any) -> np.ndarray:
        x, y, theta = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (x, y, theta)))
        u = np.array(leg.control_at(x, y, theta), dtype=np.float64)
        r, phi = relative_coordinates(x, y, theta, tx, ty)
        inside = r <= radius
        if np.any(inside):
            u[inside] = rel.control_at(r[inside], phi[inside])
        return u

    return feedback


def reference_solve(
    config: HJBConfig,
    start: Any,
    target: Any,
    current: CurrentFn | None = None,
    *,
    margin: float = DEFAULT_MARGIN,
    h: float = DEFAULT_H,
    n_theta: int = DEFAULT_N_THETA,
    tol: float = DEFAULT_TOL,
    n_controls: int = 21,
    max_sweeps: int = 1_000_000,
) -> tuple[np.ndarray, int, float]:
    """Plain Gauss–Seidel value iteration over ``n_controls`` controls (a reference).

    Same grid and chain as :func:`solve_leg`, natural node order, ``V = 0`` start, no
    coarse grids. Returns ``(value, sweeps, wall seconds)``; the value table is
    ``(n_theta, nx, ny)``.
    """
    margin, h, n_theta, _ = check_resolution(config, margin, h, n_theta)
    grid = leg_grid(config, start, target, current, margin, h, n_theta)
    value = initial_value(config, grid)
    args = kernel_args(config, grid, h)
    controls = np.linspace(-1.0, 1.0, n_controls)
    t0 = time.perf_counter()
    for n in range(1, max_sweeps + 1):
        if kern.reference_sweep(value, *args, controls) < tol:
            return value, n, time.perf_counter() - t0
    raise RuntimeError(f"reference_solve did not reach tol={tol:g} in {max_sweeps} sweeps")


__all__ = [
    "DEFAULT_N_THETA",
    "DEFAULT_TOL",
    "default_h",
    "default_handover",
    "default_margin",
    "leg_feedback",
    "reference_solve",
    "solve_leg",
]
