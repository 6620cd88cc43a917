"""Constructive paths: the default endpoints, Algorithm 1's straight initial guess and its
repair off land, random feasible missions and the greedy baseline (docs/MODEL.md §1)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.fields import UncertaintyField
from auv_gym.planning.objective import (
    PAPER_D_R,
    PAPER_N,
    PAPER_V_R,
    FloatArray,
    check_problem,
)
from auv_gym.validation import check_range

#: Relative margin kept inside the strict inequality ``|p_{i+1} - p_i| < V_R`` by the
#: constructive planners (greedy, random, initial-guess repair).
STRICT_MARGIN = 1e-9
#: Batches of 1000 rejection draws per point of :func:`random_feasible_mission`.
RANDOM_DRAW_BATCHES = 10


def default_endpoints(field: UncertaintyField | None = None) -> tuple[FloatArray, FloatArray]:
    """Coastal ``(start, end)`` of the default field (Fig. 3: both on the coast).

    The land nodes at 36.5°N (near Point Sur) and 38.0°N (near Point Reyes) chosen by
    ``scripts/make_default_field.py`` and stored in the field's metadata.
    """
    f = UncertaintyField.default() if field is None else field
    if "start" not in f.metadata or "end" not in f.metadata:
        raise ValueError(f"field {f.name!r} stores no default start/end in its metadata")
    return np.array(f.metadata["start"], dtype=np.float64), np.array(
        f.metadata["end"], dtype=np.float64
    )


def straight_initial_guess(
    start: ArrayLike, end: ArrayLike, n: int, v_r: float = PAPER_V_R
) -> FloatArray:
    """``(n, 2)``: ``n`` points evenly spaced on the segment start–end (Algorithm 1's guess).

    Feasible iff ``|end - start| < (n - 1) V_R``; otherwise ``ValueError``.
    """
    s, e = check_problem(start, end, n, 0.0, v_r)
    t = np.linspace(0.0, 1.0, n)[:, None]
    p = s + t * (e - s)
    p[0], p[-1] = s, e
    return p


def _grid_nodes(field: UncertaintyField, allow_land: bool) -> FloatArray:
    """``(M, 2)``: the field's grid nodes (lon fastest), land nodes dropped unless allowed."""
    cx, cy = np.meshgrid(field.lon, field.lat)
    nodes = np.stack([cx.ravel(), cy.ravel()], axis=-1)
    return nodes if allow_land else nodes[~field.land.ravel()]


def repair_initial_guess(
    field: UncertaintyField,
    guess: ArrayLike,
    v_r: float = PAPER_V_R,
    *,
    within_bounds: bool = True,
    allow_land: bool = False,
) -> FloatArray:
    """``(n, 2)``: ``guess`` with each inadmissible interior point moved to a grid node.

    For ``i = 2..n-1`` in turn, ``p_i`` is kept if it is admissible -- off land (unless
    ``allow_land``), inside the grid (if ``within_bounds``), ``|p_i - p_{i-1}| < V_R`` from
    the (possibly moved) previous point and ``|p_i - p_end| < (n - i) V_R`` -- and is
    otherwise replaced by the admissible grid node nearest to it. ``p_1``, ``p_n`` are
    kept. This is how :func:`~auv_gym.planning.plan_waypoints` makes Algorithm 1's evenly
    spaced guess feasible when ``allow_land=False`` and the segment start–end crosses land.
    Raises ``ValueError`` if some point has no admissible node.
    """
    p = np.array(guess, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"guess must have shape (n >= 2, 2); got {p.shape}")
    n = p.shape[0]
    s, e = check_problem(p[0], p[-1], n, 0.0, v_r)
    reach = v_r * (1.0 - STRICT_MARGIN)
    nodes = _grid_nodes(field, allow_land)
    for i in range(1, n - 1):
        remaining = (n - 1 - i) * reach
        pt = p[i : i + 1]
        ok = bool(np.hypot(*(pt[0] - p[i - 1])) < reach and np.hypot(*(pt[0] - e)) < remaining)
        if within_bounds:
            ok = ok and bool(field.contains(pt)[0])
        if not allow_land:
            ok = ok and not bool(field.land_at(pt)[0])
        if ok:
            continue
        good = (np.hypot(*(nodes - p[i - 1]).T) < reach) & (np.hypot(*(nodes - e).T) < remaining)
        if not good.any():
            raise ValueError(
                f"cannot repair point {i + 1} of {n}: no grid node off land within V_R = "
                f"{v_r:g} of point {i} from which the end stays reachable"
            )
        cand = nodes[good]
        p[i] = cand[int(np.argmin(np.hypot(*(cand - p[i]).T)))]
    p[0], p[-1] = s, e
    return p


def random_feasible_mission(
    start: ArrayLike,
    end: ArrayLike,
    n: int,
    v_r: float,
    rng: np.random.Generator,
    *,
    bounds: tuple[float, float, float, float] | None = None,
    land: Callable[[FloatArray], NDArray[np.bool_]] | None = None,
) -> FloatArray:
    """``(n, 2)``: a random path satisfying eq. 6–8 (a random "bridge" from start to end).

    Point ``p_i`` (``i = 2..n-1``) is uniform on the disc ``|p - p_{i-1}| < V_R``
    conditioned on ``|p - p_end| < (n - i) V_R`` (so the end stays reachable), if given on
    ``bounds = (lon_min, lon_max, lat_min, lat_max)``, and if given on ``not land(p)``
    (``land`` maps ``(B, 2)`` points to ``(B,)`` booleans, e.g.
    :meth:`~auv_gym.fields.UncertaintyField.land_at`). By rejection: up to
    :data:`RANDOM_DRAW_BATCHES` batches of 1000 draws, then the evenly spaced step towards
    the end if it passes the same tests; if even that fails, ``ValueError``.
    """
    s, e = check_problem(start, end, n, 0.0, v_r)
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator")
    reach = v_r * (1.0 - STRICT_MARGIN)
    p = np.empty((n, 2))
    p[0], p[-1] = s, e

    def acceptable(c: FloatArray, prev: FloatArray, remaining: float) -> NDArray[np.bool_]:
        ok = (np.hypot(*(c - prev).T) < reach) & (np.hypot(*(c - e).T) < remaining)
        if bounds is not None:
            ok &= (c[:, 0] >= bounds[0]) & (c[:, 0] <= bounds[1])
            ok &= (c[:, 1] >= bounds[2]) & (c[:, 1] <= bounds[3])
        if land is not None:
            ok &= ~np.asarray(land(c), dtype=bool)
        return np.asarray(ok)

    for i in range(1, n - 1):
        remaining = (n - 1 - i) * reach  # steps left from p_i to p_end
        prev = p[i - 1]
        point = None
        for _ in range(RANDOM_DRAW_BATCHES):
            cand = rng.uniform(-1.0, 1.0, size=(1000, 2)) * reach + prev
            k = np.flatnonzero(acceptable(cand, prev, remaining))
            if k.size:
                point = cand[k[0]]
                break
        if point is None:  # fall back on the evenly spaced step towards the end
            point = prev + (e - prev) / (n - i)
            if not acceptable(point[None, :], prev, remaining)[0]:
                raise ValueError(
                    f"random_feasible_mission: no admissible point {i + 1} of {n} found "
                    f"(off land, inside bounds, within V_R = {v_r:g}); the problem is too tight"
                )
        p[i] = point
    return p


def greedy_waypoints(
    field: UncertaintyField,
    start: ArrayLike,
    end: ArrayLike,
    n: int = PAPER_N,
    d_r: float = PAPER_D_R,
    v_r: float = PAPER_V_R,
    *,
    allow_land: bool = True,
    max_candidates: int = 40_000,
    rng: np.random.Generator | None = None,
    alpha: float = 0.0,
) -> FloatArray:
    """``(n, 2)``: the greedy baseline path (randomised if ``rng`` and ``alpha > 0``).

    Candidates are the field's grid nodes (thinned to at most ``max_candidates``; land
    nodes dropped unless ``allow_land``). For ``i = 2..n-1`` it picks the candidate of
    largest marginal gain ``R(c) prod_{k<i} phi(c, p_k)`` with ``|c - p_{i-1}| < V_R`` and
    ``|c - p_end| < (n - i) V_R``; ties (e.g. no gain anywhere) go to the candidate nearest
    the evenly spaced step towards the end. With ``rng`` and ``alpha`` in (0, 1] it picks
    uniformly among the reachable candidates of gain ``>= (1 - alpha) max gain`` instead
    (randomised greedy, GRASP-style: diverse good initial guesses for the annealing chains).
    Where no candidate is reachable, the evenly spaced step is taken; with ``allow_land=False``
    a ``ValueError`` is raised instead if that step is on land.
    """
    s, e = check_problem(start, end, n, d_r, v_r)
    check_range("alpha", alpha, 0.0, 1.0)
    stride = max(1, int(math.ceil(math.sqrt(field.values.size / max_candidates))))
    cx, cy = np.meshgrid(field.lon[::stride], field.lat[::stride])
    cand = np.stack([cx.ravel(), cy.ravel()], axis=-1)
    if not allow_land:
        cand = cand[~field.land_at(cand)]
    gain = field(cand).copy()
    reach = v_r * (1.0 - STRICT_MARGIN)
    p = np.empty((n, 2))
    p[0], p[-1] = s, e
    gain[np.hypot(*(cand - s).T) <= d_r] = 0.0
    for i in range(1, n - 1):
        prev = p[i - 1]
        ok = (np.hypot(*(cand - prev).T) < reach) & (np.hypot(*(cand - e).T) < (n - 1 - i) * reach)
        target = prev + (e - prev) / (n - i)
        if not ok.any():
            if not allow_land and bool(field.land_at(target[None, :])[0]):
                raise ValueError(
                    f"greedy_waypoints: no grid node off land within V_R = {v_r:g} of point "
                    f"{i} from which the end stays reachable, and the evenly spaced point "
                    f"{i + 1} of {n} is on land (allow_land=False)"
                )
            p[i] = target
        else:
            idx = np.flatnonzero(ok)
            g = gain[idx]
            if rng is not None and alpha > 0.0 and g.max() > 0.0:
                good = idx[g >= (1.0 - alpha) * g.max()]
                p[i] = cand[good[rng.integers(good.size)]]
            else:
                best = idx[g >= g.max()]
                p[i] = cand[best[np.argmin(np.hypot(*(cand[best] - target).T))]]
        gain[np.hypot(*(cand - p[i]).T) <= d_r] = 0.0
    return p
