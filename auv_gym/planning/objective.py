"""The objective and constraints of the waypoint problem (docs/MODEL.md §1).

A path ``P = (p_1, ..., p_N)``, ``p_i = (lon, lat)`` in degrees, gathers

    R_tot(P) = R(p_1) + sum_{i=2..N} R(p_i) prod_{k<i} phi(p_i, p_k),
    phi(p, q) = 0 if |p - q| <= D_R else 1,                                  (eq. 1-2)

so a point within ``D_R`` of any *earlier* point adds nothing, subject to

    |p_{i+1} - p_i| < V_R (i = 1..N-1),   p_1 = p_start,   p_N = p_end.       (eq. 6-8)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.config import MAX_COORDINATE
from auv_gym.fields import UncertaintyField
from auv_gym.validation import check_int, check_range

FloatArray = NDArray[np.float64]
#: An :class:`~auv_gym.fields.UncertaintyField` or any callable ``(..., 2) -> (...)``.
FieldLike = UncertaintyField | Callable[[FloatArray], FloatArray]

#: Paper values (Results): number of points, minimum useful spacing, maximum step (degrees).
PAPER_N = 15
PAPER_D_R = 0.3
PAPER_V_R = 2.0
#: Most waypoints a planner plans (``n``): checked before a path is allocated.
MAX_WAYPOINTS = 100_000


def as_points(name: str, waypoints: ArrayLike) -> FloatArray:
    """``waypoints`` as a float array of shape ``(..., N, 2)``, else ``ValueError``."""
    p = np.asarray(waypoints, dtype=np.float64)
    if p.ndim < 2 or p.shape[-1] != 2:
        raise ValueError(f"{name} must have shape (..., N, 2) as (lon, lat); got {p.shape}")
    return p


def alive(waypoints: ArrayLike, d_r: float) -> NDArray[np.bool_]:
    """``(..., N)``: whether point ``i`` counts in eq. 1 (no earlier point within ``d_r``)."""
    p = as_points("waypoints", waypoints)
    d = np.linalg.norm(p[..., :, None, :] - p[..., None, :, :], axis=-1)  # (..., N, N)
    n = p.shape[-2]
    earlier = np.tril(np.ones((n, n), dtype=bool), k=-1)  # [i, k] True for k < i
    return ~np.any((d <= d_r) & earlier, axis=-1)


def total_reduction(field: FieldLike, waypoints: ArrayLike, d_r: float = PAPER_D_R) -> Any:
    """``R_tot`` of eq. 1–2 for waypoints ``(..., N, 2)``; returns ``(...)`` (a float for one path).

    ``field`` is an :class:`~auv_gym.fields.UncertaintyField` or any callable mapping
    ``(..., 2)`` points to ``(...)`` values. O(N²) per path.
    """
    check_range("d_r", d_r, 0.0, None)
    p = as_points("waypoints", waypoints)
    r = np.asarray(field(p), dtype=np.float64)
    out = np.sum(np.where(alive(p, d_r), r, 0.0), axis=-1)
    return float(out) if out.ndim == 0 else out


def step_lengths(waypoints: ArrayLike) -> FloatArray:
    """``(..., N-1)``: ``|p_{i+1} - p_i|``."""
    p = as_points("waypoints", waypoints)
    return np.asarray(np.linalg.norm(np.diff(p, axis=-2), axis=-1))


def constraint_violations(
    waypoints: ArrayLike, start: ArrayLike, end: ArrayLike, v_r: float = PAPER_V_R
) -> list[str]:
    """Human-readable violations of eq. 6–8 for one path ``(N, 2)`` (empty if feasible)."""
    p = as_points("waypoints", waypoints)
    out = []
    steps = step_lengths(p)
    for i in np.flatnonzero(~(steps < v_r)):
        out.append(f"|p_{i + 2} - p_{i + 1}| = {steps[i]:.6g} is not < V_R = {v_r:g} (eq. 6)")
    if not np.array_equal(p[0], np.asarray(start, dtype=np.float64)):
        out.append(f"p_1 = {p[0].tolist()} is not p_start = {np.asarray(start).tolist()} (eq. 7)")
    if not np.array_equal(p[-1], np.asarray(end, dtype=np.float64)):
        out.append(f"p_N = {p[-1].tolist()} is not p_end = {np.asarray(end).tolist()} (eq. 8)")
    return out


def is_feasible(
    waypoints: ArrayLike, start: ArrayLike, end: ArrayLike, v_r: float = PAPER_V_R
) -> bool:
    """Whether one path satisfies eq. 6–8 exactly (strict ``< V_R``)."""
    return not constraint_violations(waypoints, start, end, v_r)


def check_problem(
    start: ArrayLike, end: ArrayLike, n: int, d_r: float, v_r: float
) -> tuple[FloatArray, FloatArray]:
    """Validate ``n``, ``d_r``, ``v_r`` and the endpoints; return ``(start, end)`` as ``(2,)``.

    Raises ``ValueError`` for bad values (``n`` in ``[2, MAX_WAYPOINTS]``) and for infeasible problems
    (``|end - start| >= (n - 1) V_R``: eq. 6 allows steps strictly shorter than ``V_R``).
    ``d_r``, ``v_r`` and the coordinates are bounded by
    :data:`~auv_gym.config.MAX_COORDINATE`, like every mission (a step longer than the
    largest mission could not be saved or flown).
    """
    check_int("n", n, 2, MAX_WAYPOINTS)
    check_range("d_r", d_r, 0.0, MAX_COORDINATE)
    check_range("v_r", v_r, 0.0, MAX_COORDINATE, lo_open=True)
    s = np.asarray(start, dtype=np.float64).reshape(-1)
    e = np.asarray(end, dtype=np.float64).reshape(-1)
    for name, p in (("start", s), ("end", e)):
        if p.shape != (2,) or not np.all(np.abs(p) <= MAX_COORDINATE):
            raise ValueError(
                f"{name} must be a (lon, lat) pair with |coordinate| <= {MAX_COORDINATE:g}; "
                f"got {p.tolist()}"
            )
    dist = float(np.hypot(*(e - s)))
    if not dist < (n - 1) * v_r:
        raise ValueError(
            f"infeasible problem: |end - start| = {dist:.6g} must be < (n - 1) * v_r = "
            f"{(n - 1) * v_r:g} (eq. 6 allows steps strictly shorter than V_R)"
        )
    return s, e
