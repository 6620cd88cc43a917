"""Maximally-informative waypoints: ``R_tot``, constraints and simulated annealing.

Anderson et al. (ASME DSCC 2012), eq. 1–2 and 6–8 and Appendix A / Algorithm 1
(MODEL.md §1). A path ``P = (p_1, ..., p_N)``, ``p_i = (lon, lat)`` in degrees, gathers

    R_tot(P) = R(p_1) + sum_{i=2..N} R(p_i) prod_{k<i} phi(p_i, p_k),
    phi(p, q) = 0 if |p - q| <= D_R else 1,                                  (eq. 1-2)

so a point within ``D_R`` of any *earlier* point adds nothing, subject to

    |p_{i+1} - p_i| < V_R (i = 1..N-1),   p_1 = p_start,   p_N = p_end.       (eq. 6-8)

:func:`plan_waypoints` maximises ``R_tot`` and returns a :class:`Mission`. Methods:

- ``"paper"`` -- Algorithm 1 read literally: energy ``E = -R_tot``, ``tau_0 = 100``,
  ``tau <- 0.99 tau`` when ``n_attempts >= 2000`` or ``n_success >= 20`` (both counters then
  reset to 1, so a level holds at most 1999 attempts or 19 acceptances), stop when
  ``tau < 1e-8``; a move adds ``N(0, 0.01^2 I)`` to one interior point, re-drawn until the
  constraints hold (re-draws are not attempts); accept when ``exp((E - E')/tau) > U[0, 1)``.
  The initial guess is ``n`` points evenly spaced on the segment start–end (with
  ``allow_land=False``, points of it on land are moved to the nearest sea grid node within
  the step limits, :func:`repair_initial_guess`). The chain's *final* state is returned, as
  in Algorithm 1; the best state it visited is reported beside it in
  ``Mission.info["best_seen_reduction"]`` / ``["best_seen_waypoints"]`` (on the default
  field they coincide for seeds 0–2: the schedule ends frozen in a local optimum).
- ``"adaptive"`` -- the stronger option (beyond the paper): ``chains`` independent chains
  (default 8) started from the greedy path and from randomised (GRASP-style) greedy paths,
  each cooled like the paper but 3x faster by default (:meth:`AnnealingSchedule.adaptive`)
  with the step standard deviation adapted per level towards
  :data:`ADAPTIVE_TARGET_ACCEPTANCE` (between ``step_std / 100`` and ``V_R / 2``), so the
  hot phase crosses the map instead of diffusing by 0.01° steps and the cold phase refines;
  a chain stops once frozen (:data:`ADAPTIVE_FREEZE_LEVELS` levels below
  :data:`ADAPTIVE_FREEZE_RATE` acceptance). Each chain keeps the best state it visited
  (standard SA practice, unlike Algorithm 1's final state; its initial state counts, so
  the result is never below the greedy path chain 0 starts from) and the best of those
  is returned (``info["chain_values"]``; ``info["chain_final_values"]`` holds the final
  states).
- ``"greedy"`` -- baseline: each interior point in turn is the grid node of largest
  marginal gain reachable from the previous one from which the end stays reachable.
- ``"random"`` -- baseline: the best of ``restarts`` random feasible missions
  (:func:`random_feasible_mission`; off land when ``allow_land=False``).

Measured by ``scripts/bench_planning.py --skip-timing`` (10 seeds on the default field,
8 seeds on each of three random 4-peak fields; fractions of the best value found). On
the default field **the greedy baseline (8.11, 0.92 of the best) beats the paper's literal
Algorithm 1** (mean 5.88, 0.60–0.73 of the best): the paper's method only beats the
random baseline (mean 3.20). ``"adaptive"`` reaches 8.46–8.79 (0.96–1.00, mean 0.98),
above greedy on every seed. On the 4-peak fields greedy reaches 0.72–0.82, the paper's
method 0.34–0.81 (its mean below greedy's on every field), ``"adaptive"`` 0.96–1.00
(1.35–2.4x the paper's mean).

Speed. A move changes one point, so ``Delta R_tot`` is computed in O(N) from a cached
closeness matrix and the per-point count of earlier points within ``D_R`` (instead of the
O(N²) re-evaluation), and the constraint check is O(1) (the two neighbouring steps, plus
the bounds and land checks). While acceptances are frequent the loop runs in scalar Python
(no NumPy call per move); once they are rare a batch of upcoming attempts is evaluated at
once against the unchanged state -- every attempt before the first acceptance is a
rejection, so this is the same chain, move for move, as the sequential algorithm given the
same random numbers (``incremental=False`` runs that sequential algorithm with full
re-evaluation, as the reference the tests and benchmark compare against).

Constraints beyond the paper, both documented flags of :func:`plan_waypoints`:
``within_bounds=True`` keeps interior points inside the field's lon/lat box (``R`` is not
known outside); ``allow_land=True`` lets interior points lie over land (the paper does not
forbid it; ``R = 0`` on land in the shipped field, so they gain nothing there), and
``allow_land=False`` keeps them off land nodes in every method (annealing moves onto land
are rejected; greedy and random draw only sea points; the paper's default guess is
repaired).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.config import _check_choice, _check_int, _check_range
from auv_gym.fields import UncertaintyField
from auv_gym.io import write_text_atomic

FloatArray = NDArray[np.float64]
Method = Literal["paper", "adaptive", "greedy", "random"]
METHODS: tuple[str, ...] = ("paper", "adaptive", "greedy", "random")

#: Paper values (Results): number of points, minimum useful spacing, maximum step (degrees).
PAPER_N = 15
PAPER_D_R = 0.3
PAPER_V_R = 2.0
#: Acceptance rate the ``"adaptive"`` method steers each chain's step size towards.
ADAPTIVE_TARGET_ACCEPTANCE = 0.3
#: Smallest step of the ``"adaptive"`` method, as a fraction of ``schedule.step_std``.
ADAPTIVE_STEP_FLOOR = 0.01
#: The ``"adaptive"`` method stops a chain after ADAPTIVE_FREEZE_LEVELS consecutive
#: temperature levels with acceptance rate below ADAPTIVE_FREEZE_RATE (it is frozen; the
#: paper's method always runs down to t_min).
ADAPTIVE_FREEZE_LEVELS = 10
ADAPTIVE_FREEZE_RATE = 0.05
#: Randomisation of the greedy initial guesses of chains 2.. of the ``"adaptive"`` method.
ADAPTIVE_GREEDY_ALPHA = 0.5
#: Default number of chains of the ``"adaptive"`` method.
ADAPTIVE_CHAINS = 8
#: Default number of random feasible missions of the ``"random"`` baseline.
RANDOM_RESTARTS = 200
#: Consecutive infeasible proposals after which a move is declared impossible.
MAX_REDRAWS = 100_000
#: Batched evaluation: batch size ~ _BATCH_FACTOR / (acceptance rate of the previous level),
#: used once that size reaches _BATCH_MIN (break-even of ~7 us per scalar attempt against
#: ~100 us per NumPy batch; tuned on the default field; speed only, the
#: chain is the same either way).
_BATCH_FACTOR = 2.0
_BATCH_MIN = 48
#: Relative margin kept inside the strict inequality ``|p_{i+1} - p_i| < V_R`` by the
#: constructive planners (greedy, random, initial-guess repair).
_STRICT_MARGIN = 1e-9
#: Batches of 1000 rejection draws per point of :func:`random_feasible_mission`.
_RANDOM_DRAW_BATCHES = 10


# ------------------------------------------------------------------------------ schedule
@dataclass(frozen=True)
class AnnealingSchedule:
    """Cooling schedule of Algorithm 1 (defaults: the paper's, Appendix A).

    - ``t0`` -- initial temperature (paper: 100), in units of ``R``.
    - ``cooling`` -- factor per level, ``tau <- cooling * tau`` (paper: 0.99), in (0, 1).
    - ``t_min`` -- stop when ``tau < t_min`` (paper: 1e-8).
    - ``max_attempts`` -- a level ends when ``n_attempts >= max_attempts`` (paper: 2000).
    - ``max_successes`` -- ... or when ``n_success >= max_successes`` (paper: 20).
    - ``step_std`` -- standard deviation of the move, degrees (paper: 0.01); the
      ``"adaptive"`` method starts from it and never goes below it.
    """

    t0: float = 100.0
    cooling: float = 0.99
    t_min: float = 1e-8
    max_attempts: int = 2000
    max_successes: int = 20
    step_std: float = 0.01

    def __post_init__(self) -> None:
        _check_range("t0", self.t0, 0.0, None, lo_open=True)
        _check_range("cooling", self.cooling, 0.0, 1.0, lo_open=True, hi_open=True)
        _check_range("t_min", self.t_min, 0.0, self.t0, lo_open=True)
        _check_int("max_attempts", self.max_attempts, 2)
        _check_int("max_successes", self.max_successes, 2)
        _check_range("step_std", self.step_std, 0.0, None, lo_open=True)

    @classmethod
    def paper(cls) -> AnnealingSchedule:
        """The paper's schedule (Appendix A): 2292 levels from 100 to 1e-8."""
        return cls()

    @classmethod
    def short(cls) -> AnnealingSchedule:
        """A short schedule (``cooling = 0.9``: 219 levels, 500 attempts / 20 successes) for
        tests and quick looks; not the paper's."""
        return cls(cooling=0.9, max_attempts=500)

    @classmethod
    def adaptive(cls) -> AnnealingSchedule:
        """Default of the ``"adaptive"`` method: the paper's, cooled 3x faster
        (``cooling = 0.97``: 763 levels); adapted steps make up for the fewer levels."""
        return cls(cooling=0.97)

    @property
    def n_levels(self) -> int:
        """Number of temperatures ``tau_0 cooling^k >= t_min`` the loop runs at."""
        return int(math.floor(math.log(self.t_min / self.t0) / math.log(self.cooling) + 1e-12)) + 1


@dataclass(frozen=True)
class AnnealingHistory:
    """Per-level record of one chain: ``(L,)`` lists, one entry per temperature level.

    ``temperature`` of the level, ``energy`` (``-R_tot``) at its end, ``acceptance``
    (acceptances / attempts in the level), ``attempts`` and ``step_std`` used.
    """

    temperature: list[float]
    energy: list[float]
    acceptance: list[float]
    attempts: list[int]
    step_std: list[float]

    def __len__(self) -> int:
        return len(self.temperature)


# ------------------------------------------------------------------------------- mission
@dataclass(frozen=True, eq=False)
class Mission:
    """A planned sequence of waypoints (what ``AUVWaypoint-v0`` runs).

    - ``waypoints`` -- ``(n, 2)`` (lon, lat), degrees; ``waypoints[0]`` is the start,
      ``waypoints[-1]`` the end.
    - ``total_reduction`` -- ``R_tot`` of eq. 1 on the field it was planned on.
    - ``d_r``, ``v_r`` -- the ``D_R`` and ``V_R`` used; ``method``, ``seed``, ``field_name``.
    - ``history`` -- the annealing record of the returned chain (``None`` for baselines).
    - ``info`` -- method-specific numbers (attempts, chains' values, timings).
    """

    waypoints: FloatArray
    total_reduction: float
    d_r: float = PAPER_D_R
    v_r: float = PAPER_V_R
    method: str = "paper"
    seed: int | None = None
    field_name: str = "custom"
    history: AnnealingHistory | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        wp = np.array(self.waypoints, dtype=np.float64)
        if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] < 2:
            raise ValueError(f"waypoints must have shape (n >= 2, 2); got {wp.shape}")
        if not np.all(np.isfinite(wp)):
            raise ValueError("waypoints must be finite")
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints", wp)

    @property
    def n(self) -> int:
        """Number of waypoints, start and end included."""
        return int(self.waypoints.shape[0])

    @property
    def start(self) -> FloatArray:
        return self.waypoints[0]

    @property
    def end(self) -> FloatArray:
        return self.waypoints[-1]

    def to_dict(self) -> dict[str, Any]:
        return {
            "waypoints": self.waypoints.tolist(),
            "total_reduction": self.total_reduction,
            "d_r": self.d_r,
            "v_r": self.v_r,
            "method": self.method,
            "seed": self.seed,
            "field_name": self.field_name,
            "history": None if self.history is None else asdict(self.history),
            "info": self.info,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Mission:
        if "waypoints" not in data:
            raise ValueError("mission data must contain 'waypoints'")
        hist = data.get("history")
        wp = np.asarray(data["waypoints"], dtype=np.float64)
        return cls(
            waypoints=wp,
            total_reduction=float(data.get("total_reduction", float("nan"))),
            d_r=float(data.get("d_r", PAPER_D_R)),
            v_r=float(data.get("v_r", PAPER_V_R)),
            method=str(data.get("method", "unknown")),
            seed=data.get("seed"),
            field_name=str(data.get("field_name", "custom")),
            history=None if hist is None else AnnealingHistory(**hist),
            info=dict(data.get("info") or {}),
        )

    def to_json(self, path: str | os.PathLike[str]) -> None:
        """Write the mission as JSON, atomically (floats round-trip exactly)."""
        write_text_atomic(path, json.dumps(self.to_dict()))

    @classmethod
    def from_json(cls, path: str | os.PathLike[str]) -> Mission:
        with open(path, encoding="utf-8") as fh:
            return cls.from_dict(json.load(fh))


# ----------------------------------------------------------------------------- objective
FieldLike = UncertaintyField | Callable[[FloatArray], FloatArray]


def _as_points(name: str, waypoints: ArrayLike) -> FloatArray:
    p = np.asarray(waypoints, dtype=np.float64)
    if p.ndim < 2 or p.shape[-1] != 2:
        raise ValueError(f"{name} must have shape (..., N, 2) as (lon, lat); got {p.shape}")
    return p


def window(p: ArrayLike, q: ArrayLike, d_r: float) -> NDArray[np.float64]:
    """``phi(p, q)`` of eq. 2: 0 where ``|p - q| <= d_r``, else 1; shapes ``(..., 2) -> (...)``."""
    d = np.linalg.norm(np.asarray(p, dtype=np.float64) - np.asarray(q, dtype=np.float64), axis=-1)
    return np.where(d <= d_r, 0.0, 1.0)


def alive(waypoints: ArrayLike, d_r: float) -> NDArray[np.bool_]:
    """``(..., N)``: whether point ``i`` counts in eq. 1 (no earlier point within ``d_r``)."""
    p = _as_points("waypoints", waypoints)
    d = np.linalg.norm(p[..., :, None, :] - p[..., None, :, :], axis=-1)  # (..., N, N)
    n = p.shape[-2]
    earlier = np.tril(np.ones((n, n), dtype=bool), k=-1)  # [i, k] True for k < i
    return ~np.any((d <= d_r) & earlier, axis=-1)


def total_reduction(field: FieldLike, waypoints: ArrayLike, d_r: float = PAPER_D_R) -> Any:
    """``R_tot`` of eq. 1–2 for waypoints ``(..., N, 2)``; returns ``(...)`` (a float for one path).

    ``field`` is an :class:`~auv_gym.fields.UncertaintyField` or any callable mapping
    ``(..., 2)`` points to ``(...)`` values. O(N²) per path.
    """
    _check_range("d_r", d_r, 0.0, None)
    p = _as_points("waypoints", waypoints)
    r = np.asarray(field(p), dtype=np.float64)
    out = np.sum(np.where(alive(p, d_r), r, 0.0), axis=-1)
    return float(out) if out.ndim == 0 else out


def step_lengths(waypoints: ArrayLike) -> FloatArray:
    """``(..., N-1)``: ``|p_{i+1} - p_i|``."""
    p = _as_points("waypoints", waypoints)
    return np.asarray(np.linalg.norm(np.diff(p, axis=-2), axis=-1))


def constraint_violations(
    waypoints: ArrayLike, start: ArrayLike, end: ArrayLike, v_r: float = PAPER_V_R
) -> list[str]:
    """Human-readable violations of eq. 6–8 for one path ``(N, 2)`` (empty if feasible)."""
    p = _as_points("waypoints", waypoints)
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


# ---------------------------------------------------------------------- endpoints, guesses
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


def _check_problem(
    start: ArrayLike, end: ArrayLike, n: int, d_r: float, v_r: float
) -> tuple[FloatArray, FloatArray]:
    _check_int("n", n, 2)
    _check_range("d_r", d_r, 0.0, None)
    _check_range("v_r", v_r, 0.0, None, lo_open=True)
    s = np.asarray(start, dtype=np.float64).reshape(-1)
    e = np.asarray(end, dtype=np.float64).reshape(-1)
    for name, p in (("start", s), ("end", e)):
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{name} must be a finite (lon, lat) pair; got {p.tolist()}")
    dist = float(np.hypot(*(e - s)))
    if not dist < (n - 1) * v_r:
        raise ValueError(
            f"infeasible problem: |end - start| = {dist:.6g} must be < (n - 1) * v_r = "
            f"{(n - 1) * v_r:g} (eq. 6 allows steps strictly shorter than V_R)"
        )
    return s, e


def straight_initial_guess(
    start: ArrayLike, end: ArrayLike, n: int, v_r: float = PAPER_V_R
) -> FloatArray:
    """``(n, 2)``: ``n`` points evenly spaced on the segment start–end (Algorithm 1's guess).

    Feasible iff ``|end - start| < (n - 1) V_R``; otherwise ``ValueError``.
    """
    s, e = _check_problem(start, end, n, 0.0, v_r)
    t = np.linspace(0.0, 1.0, n)[:, None]
    p = s + t * (e - s)
    p[0], p[-1] = s, e
    return p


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
    kept. This is how :func:`plan_waypoints` makes Algorithm 1's evenly spaced guess
    feasible when ``allow_land=False`` and the segment start–end crosses land. Raises
    ``ValueError`` if some point has no admissible node.
    """
    p = np.array(guess, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"guess must have shape (n >= 2, 2); got {p.shape}")
    n = p.shape[0]
    s, e = _check_problem(p[0], p[-1], n, 0.0, v_r)
    reach = v_r * (1.0 - _STRICT_MARGIN)
    cx, cy = np.meshgrid(field.lon, field.lat)
    nodes = np.stack([cx.ravel(), cy.ravel()], axis=-1)
    if not allow_land:
        nodes = nodes[~field.land.ravel()]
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
    :data:`_RANDOM_DRAW_BATCHES` batches of 1000 draws, then the evenly spaced step towards
    the end if it passes the same tests; if even that fails, ``ValueError``.
    """
    s, e = _check_problem(start, end, n, 0.0, v_r)
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator")
    reach = v_r * (1.0 - _STRICT_MARGIN)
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
        for _ in range(_RANDOM_DRAW_BATCHES):
            cand = rng.uniform(-1.0, 1.0, size=(1000, 2)) * reach + prev
            k = np.flatnonzero(acceptable(cand, prev, remaining))
            if k.size:
                p[i] = cand[k[0]]
                break
        else:
            step = (prev + (e - prev) / (n - i))[None, :]
            if not acceptable(step, prev, remaining)[0]:
                raise ValueError(
                    f"random_feasible_mission: no admissible point {i + 1} of {n} found "
                    f"(off land, inside bounds, within V_R = {v_r:g}); the problem is too tight"
                )
            p[i] = step[0]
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
    """
    s, e = _check_problem(start, end, n, d_r, v_r)
    _check_range("alpha", alpha, 0.0, 1.0)
    stride = max(1, int(math.ceil(math.sqrt(field.values.size / max_candidates))))
    lon, lat = field.lon[::stride], field.lat[::stride]
    cx, cy = np.meshgrid(lon, lat)
    cand = np.stack([cx.ravel(), cy.ravel()], axis=-1)
    if not allow_land:
        cand = cand[~field.land_at(cand)]
    value = field(cand)
    reach = v_r * (1.0 - _STRICT_MARGIN)
    p = np.empty((n, 2))
    p[0], p[-1] = s, e
    gain = value.copy()
    gain[np.hypot(*(cand - s).T) <= d_r] = 0.0
    for i in range(1, n - 1):
        prev = p[i - 1]
        ok = (np.hypot(*(cand - prev).T) < reach) & (np.hypot(*(cand - e).T) < (n - 1 - i) * reach)
        target = prev + (e - prev) / (n - i)
        if not ok.any():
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


# ------------------------------------------------------------------------------- annealing
class _Stream:
    """Pre-drawn random numbers with a cursor, from a Generator of their own.

    Drawing in blocks keeps NumPy calls out of the inner loop; a stream per kind of number
    (proposals, uniforms) makes the sequence independent of how far ahead a batch peeks,
    so scalar, batched and reference runs consume identical numbers.
    """

    def __init__(self, draw: Callable[[int], list[NDArray[Any]]], block: int = 1 << 15) -> None:
        self._draw = draw
        self._block = block
        self.arrays: list[NDArray[Any]] = [a[:0] for a in draw(1)]
        self._lists: list[list[Any]] | None = None
        self.pos = 0
        self.size = 0

    @property
    def lists(self) -> list[list[Any]]:
        """The arrays as Python lists (built on first use per block: scalar indexing)."""
        if self._lists is None:
            self._lists = [a.tolist() for a in self.arrays]
        return self._lists

    def ensure(self, k: int) -> None:
        """Make at least ``k`` numbers available from the cursor."""
        if self.size - self.pos >= k:
            return
        new = self._draw(max(self._block, k))
        self.arrays = [
            np.concatenate([a[self.pos :], b]) for a, b in zip(self.arrays, new, strict=True)
        ]
        self._lists = None
        self.size = int(self.arrays[0].shape[0])
        self.pos = 0


@dataclass
class _ChainResult:
    """One chain: its final state ``waypoints`` and the best state it visited ``best``."""

    waypoints: FloatArray
    history: AnnealingHistory
    attempts: int
    proposals: int
    batched_attempts: int
    best: FloatArray


def _anneal(
    field: UncertaintyField,
    initial: FloatArray,
    d_r: float,
    v_r: float,
    schedule: AnnealingSchedule,
    seed: np.random.SeedSequence,
    *,
    adaptive: bool = False,
    within_bounds: bool = True,
    allow_land: bool = True,
    incremental: bool = True,
    progress: bool = False,
    desc: str = "annealing",
) -> _ChainResult:
    """One chain of Algorithm 1 from ``initial`` ``(N, 2)`` (see the module docstring)."""
    from tqdm.auto import tqdm

    n = initial.shape[0]
    if n < 3:
        hist = AnnealingHistory([], [], [], [], [])
        return _ChainResult(initial.copy(), hist, 0, 0, 0, initial.copy())
    rng_prop, rng_u = (np.random.default_rng(s) for s in seed.spawn(2))

    def draw_proposals(k: int) -> list[NDArray[Any]]:
        return [
            rng_prop.integers(1, n - 1, size=k),
            rng_prop.standard_normal(k),
            rng_prop.standard_normal(k),
        ]

    props = _Stream(draw_proposals)
    unif = _Stream(lambda k: [rng_u.random(k)])

    rfun = field.scalar_function()
    lfun = field.scalar_land_function()
    x0, x1, y0, y1 = field.bounds
    dr2 = d_r * d_r
    # Strictly inside |step| < V_R with a 1e-12 relative margin, so that the exact check
    # of eq. 6 on the result (in norms, not squares) can never disagree by rounding.
    vr2 = (v_r * (1.0 - 1e-12)) ** 2
    xs: list[float] = initial[:, 0].tolist()
    ys: list[float] = initial[:, 1].tolist()
    rv: list[float] = [rfun(a, b) for a, b in zip(xs, ys, strict=True)]
    close = [
        [i != j and (xs[i] - xs[j]) ** 2 + (ys[i] - ys[j]) ** 2 <= dr2 for j in range(n)]
        for i in range(n)
    ]
    cover = [sum(close[i][:i]) for i in range(n)]
    r_cur = sum(r for r, c in zip(rv, cover, strict=True) if c == 0)
    if not incremental:
        pts = initial.copy()
        r_cur = float(total_reduction(field, pts, d_r))
    # Best state seen (the initial one included): returned by "adaptive", reported by "paper".
    best_r, best_xs, best_ys = r_cur, xs.copy(), ys.copy()

    def feasible(i: int, px: float, py: float) -> bool:
        dx, dy = px - xs[i - 1], py - ys[i - 1]
        if dx * dx + dy * dy >= vr2:
            return False
        dx, dy = xs[i + 1] - px, ys[i + 1] - py
        if dx * dx + dy * dy >= vr2:
            return False
        if within_bounds and not (x0 <= px <= x1 and y0 <= py <= y1):
            return False
        return allow_land or not lfun(px, py)

    def delta(i: int, px: float, py: float) -> tuple[float, float, int]:
        """O(N): change of R_tot, new R(p_i) and the new count of earlier close points."""
        rn = rfun(px, py)
        ci = 0
        for k in range(i):
            dx, dy = px - xs[k], py - ys[k]
            if dx * dx + dy * dy <= dr2:
                ci += 1
        d = (rn if ci == 0 else 0.0) - (rv[i] if cover[i] == 0 else 0.0)
        row = close[i]
        for j in range(i + 1, n):
            dx, dy = px - xs[j], py - ys[j]
            c_new = dx * dx + dy * dy <= dr2
            if c_new != row[j]:
                if c_new:
                    if cover[j] == 0:
                        d -= rv[j]
                elif cover[j] == 1:
                    d += rv[j]
        return d, rn, ci

    def accept(i: int, px: float, py: float, rn: float, ci: int) -> None:
        xs[i], ys[i], rv[i], cover[i] = px, py, rn, ci
        row = close[i]
        for j in range(n):
            if j == i:
                continue
            dx, dy = px - xs[j], py - ys[j]
            c_new = dx * dx + dy * dy <= dr2
            if c_new != row[j]:
                row[j] = c_new
                close[j][i] = c_new
                if j > i:
                    cover[j] += 1 if c_new else -1

    ar = np.arange(n)
    vfun = field.vector_function(assume_inside=within_bounds)
    # NumPy mirrors of the state for batched evaluation, rebuilt lazily after acceptances.
    mirror: dict[str, NDArray[Any]] = {}

    def sync_mirrors(i: int) -> None:
        """After an acceptance moved point ``i``: update the mirrors in place."""
        if not mirror:
            return
        mirror["X"][i], mirror["Y"][i], mirror["RV"][i] = xs[i], ys[i], rv[i]
        mirror["CL"][i, :] = close[i]
        mirror["CL"][:, i] = close[i]
        mirror["COV"][:] = cover
        np.equal(mirror["COV"], 0, out=mirror["ALIVE0"], casting="unsafe")

    def mirrors() -> dict[str, NDArray[Any]]:
        if not mirror:
            mirror.update(
                X=np.array(xs),
                Y=np.array(ys),
                RV=np.array(rv),
                COV=np.array(cover),
                ALIVE0=(np.array(cover) == 0).astype(np.float64),
                CL=np.array(close, dtype=np.int64),
            )
        return mirror

    def batch(i_arr: NDArray[np.intp], px: FloatArray, py: FloatArray) -> FloatArray:
        """Vectorised :func:`delta` for ``(B,)`` candidate moves against the current state."""
        m = mirrors()
        X, Y, RV, COV, A0 = m["X"], m["Y"], m["RV"], m["COV"], m["ALIVE0"]
        rn = vfun(px, py)
        cn = (px[:, None] - X) ** 2 + (py[:, None] - Y) ** 2 <= dr2  # (B, N)
        cn[np.arange(i_arr.size), i_arr] = False
        earlier = ar < i_arr[:, None]
        ci = np.count_nonzero(cn & earlier, axis=1)
        d = np.where(ci == 0, rn, 0.0) - (A0 * RV)[i_arr]
        chg = (cn - m["CL"][i_arr]) * ~earlier  # j > i only (the j = i entry is 0 - 0)
        d += (((COV + chg) == 0) - A0) @ RV
        return np.asarray(d)

    hist = AnnealingHistory([], [], [], [], [])
    tau = schedule.t0
    std = schedule.step_std
    # "adaptive": from step_std up to V_R / 2 when hot, down to step_std / 100 when cold
    # (so acceptances stay frequent and the last levels refine instead of stalling).
    std_min = schedule.step_std * ADAPTIVE_STEP_FLOOR
    std_max = max(schedule.step_std, 0.5 * v_r)
    n_att = n_succ = 0
    lvl_att = lvl_acc = 0
    total_att = total_batched = total_props = 0
    rate = 1.0  # acceptance rate of the previous level: picks scalar or batched evaluation
    feas_rate = 1.0
    infeasible_run = 0
    frozen = 0  # consecutive levels without an acceptance ("adaptive" stops after ADAPTIVE_FREEZE_LEVELS)
    bar = tqdm(
        total=schedule.n_levels, desc=desc, disable=not progress, mininterval=0.5, leave=False
    )

    def end_level() -> None:
        hist.temperature.append(tau)
        hist.energy.append(-r_cur)
        hist.acceptance.append(lvl_acc / lvl_att if lvl_att else 0.0)
        hist.attempts.append(lvl_att)
        hist.step_std.append(std)

    while tau >= schedule.t_min:
        n_att += 1
        if n_att >= schedule.max_attempts or n_succ >= schedule.max_successes:
            end_level()
            rate = lvl_acc / lvl_att if lvl_att else 1.0
            frozen = frozen + 1 if rate < ADAPTIVE_FREEZE_RATE else 0
            if adaptive and frozen >= ADAPTIVE_FREEZE_LEVELS:
                break
            if adaptive:
                std = min(
                    max(std * math.exp(2.0 * (rate - ADAPTIVE_TARGET_ACCEPTANCE)), std_min), std_max
                )
            tau *= schedule.cooling
            n_att = n_succ = 1
            lvl_att = lvl_acc = 0
            bar.update(1)
        limit = schedule.max_attempts - n_att if tau >= schedule.t_min else 1
        size = min(limit, 4096, int(math.ceil(_BATCH_FACTOR / max(rate, 1e-6))))
        if incremental and size >= _BATCH_MIN:
            # Batched: all attempts up to the first acceptance are rejections of the same
            # state, so evaluating them at once is the sequential chain exactly.
            chunk = int(size / max(feas_rate, 0.05) * 1.2) + 8
            props.ensure(chunk)
            p0 = props.pos
            ia = props.arrays[0][p0 : p0 + chunk]
            X, Y = mirrors()["X"], mirrors()["Y"]
            px = X[ia] + std * props.arrays[1][p0 : p0 + chunk]
            py = Y[ia] + std * props.arrays[2][p0 : p0 + chunk]
            ok = ((px - X[ia - 1]) ** 2 + (py - Y[ia - 1]) ** 2 < vr2) & (
                (X[ia + 1] - px) ** 2 + (Y[ia + 1] - py) ** 2 < vr2
            )
            if within_bounds:
                ok &= (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
            if not allow_land:
                ok &= ~field.land_at(np.stack([px, py], axis=-1))
            fpos = np.flatnonzero(ok)[:size]
            feas_rate = max(np.count_nonzero(ok) / ok.size, 1e-3)
            if fpos.size == 0:
                infeasible_run += chunk
                if infeasible_run > MAX_REDRAWS:
                    raise RuntimeError(
                        f"no feasible move in {infeasible_run} proposals; the problem is too tight"
                    )
                props.pos += chunk
                total_props += chunk
                n_att -= 1  # no attempt was made
                continue
            infeasible_run = 0
            unif.ensure(fpos.size)
            u = unif.arrays[0][unif.pos : unif.pos + fpos.size]
            d = batch(ia[fpos], px[fpos], py[fpos])
            acc = (d >= 0.0) | (np.exp(np.minimum(d, 0.0) / tau) > u)
            hits = np.flatnonzero(acc)
            m = int(hits[0]) + 1 if hits.size else fpos.size
            props.pos = p0 + int(fpos[m - 1]) + 1
            total_props += int(fpos[m - 1]) + 1
            unif.pos += m
            n_att += m - 1
            lvl_att += m
            total_att += m
            total_batched += m
            if hits.size:
                k = int(fpos[m - 1])
                i, qx, qy = int(ia[k]), float(px[k]), float(py[k])
                dd, rn, ci = delta(i, qx, qy)
                accept(i, qx, qy, rn, ci)
                sync_mirrors(i)
                r_cur += dd
                n_succ += 1
                lvl_acc += 1
                if r_cur > best_r:
                    best_r, best_xs, best_ys = r_cur, xs.copy(), ys.copy()
            continue
        # Scalar: one attempt; re-draw until the constraints hold (Algorithm 1's repeat).
        while True:
            if props.pos >= props.size:
                props.ensure(1)
            k = props.pos
            props.pos += 1
            total_props += 1
            i = props.lists[0][k]
            qx = xs[i] + std * props.lists[1][k]
            qy = ys[i] + std * props.lists[2][k]
            if feasible(i, qx, qy):
                infeasible_run = 0
                break
            infeasible_run += 1
            if infeasible_run > MAX_REDRAWS:
                raise RuntimeError(
                    f"no feasible move in {infeasible_run} proposals; the problem is too tight"
                )
        if unif.pos >= unif.size:
            unif.ensure(1)
        uu = unif.lists[0][unif.pos]
        unif.pos += 1
        lvl_att += 1
        total_att += 1
        if incremental:
            dd, rn, ci = delta(i, qx, qy)
        else:
            trial = pts.copy()
            trial[i] = (qx, qy)
            r_new = float(total_reduction(field, trial, d_r))
            dd = r_new - r_cur
        if dd >= 0.0 or math.exp(dd / tau) > uu:
            if incremental:
                accept(i, qx, qy, rn, ci)
                sync_mirrors(i)
                r_cur += dd
            else:
                xs[i], ys[i] = qx, qy
                pts = trial
                r_cur = r_new
            n_succ += 1
            lvl_acc += 1
            if r_cur > best_r:
                best_r, best_xs, best_ys = r_cur, xs.copy(), ys.copy()
    else:
        end_level()
    bar.close()
    out = np.column_stack([xs, ys])
    out[0], out[-1] = initial[0], initial[-1]
    best = np.column_stack([best_xs, best_ys])
    best[0], best[-1] = initial[0], initial[-1]
    return _ChainResult(out, hist, total_att, total_props, total_batched, best)


# ------------------------------------------------------------------------------- planner
def _resolve_seed(seed: int | None) -> int:
    if seed is None:
        return int(np.random.SeedSequence().entropy) % (2**63)  # type: ignore[arg-type]
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer or None; got {seed!r}")
    return int(seed)


def plan_waypoints(
    field: UncertaintyField,
    start: ArrayLike | None = None,
    end: ArrayLike | None = None,
    n: int = PAPER_N,
    d_r: float = PAPER_D_R,
    v_r: float = PAPER_V_R,
    schedule: AnnealingSchedule | None = None,
    seed: int | None = None,
    method: Method = "paper",
    *,
    chains: int = ADAPTIVE_CHAINS,
    restarts: int = RANDOM_RESTARTS,
    initial: ArrayLike | None = None,
    within_bounds: bool = True,
    allow_land: bool = True,
    incremental: bool = True,
    progress: bool = False,
) -> Mission:
    """Plan ``n`` waypoints from ``start`` to ``end`` maximising ``R_tot`` (eq. 1) s.t. eq. 6–8.

    Parameters
    ----------
    field:
        The uncertainty-reduction field ``R``.
    start, end:
        ``(2,)`` (lon, lat) of ``p_1`` and ``p_N``; ``None`` takes :func:`default_endpoints`
        of ``field`` (the coastal points of the default field).
    n, d_r, v_r:
        ``N``, ``D_R``, ``V_R`` (paper: 15, 0.3, 2 degrees).
    schedule:
        Cooling schedule; default :meth:`AnnealingSchedule.paper`
        (:meth:`AnnealingSchedule.adaptive` for ``method="adaptive"``).
    seed:
        Seed of every random draw (``None``: fresh entropy, recorded in the mission).
    method:
        ``"paper"`` (Algorithm 1), ``"adaptive"`` (stronger: ``chains`` adaptive-step
        chains, best kept), ``"greedy"`` or ``"random"`` (baselines; ``restarts`` random
        feasible missions). See the module docstring.
    initial:
        ``(n, 2)`` feasible initial guess for ``"paper"`` (default: evenly spaced on the
        segment, Algorithm 1, with points that break ``allow_land=False`` or
        ``within_bounds`` moved to the nearest admissible grid node by
        :func:`repair_initial_guess`; a given ``initial`` is not repaired).
    within_bounds:
        Keep interior points inside the field's grid box (default ``True``).
    allow_land:
        Interior points may lie over land (default ``True``, as in the paper); ``False``
        rejects moves onto land nodes (a given ``initial`` must then be off land; the
        default guess is repaired).
    incremental:
        ``False`` re-evaluates ``R_tot`` in full (O(N²)) at every attempt, sequentially: the
        reference implementation of the same chain, for tests and benchmarks.
    progress:
        Show a progress bar over temperature levels.

    Raises ``ValueError`` for bad arguments and for infeasible problems
    (``|end - start| >= (n - 1) V_R``).
    """
    import time

    _check_choice("method", method, METHODS)
    if start is None or end is None:
        ds, de = default_endpoints(field)
        start = ds if start is None else start
        end = de if end is None else end
    s, e = _check_problem(start, end, n, d_r, v_r)
    if schedule is None:
        sched = AnnealingSchedule.adaptive() if method == "adaptive" else AnnealingSchedule.paper()
    else:
        sched = schedule
    if not isinstance(sched, AnnealingSchedule):
        raise ValueError(f"schedule must be an AnnealingSchedule; got {type(sched).__name__}")
    _check_int("chains", chains, 1)
    _check_int("restarts", restarts, 1)
    seed_i = _resolve_seed(seed)
    ss = np.random.SeedSequence(seed_i)
    bounds = field.bounds if within_bounds else None
    t_start, c_start = time.perf_counter(), time.process_time()

    def finish(p: FloatArray, history: AnnealingHistory | None, info: dict[str, Any]) -> Mission:
        bad = constraint_violations(p, s, e, v_r)
        if bad:  # pragma: no cover - the planners construct feasible paths
            raise RuntimeError(f"planner {method!r} produced an infeasible path: {bad}")
        info = dict(
            info,
            seconds=time.perf_counter() - t_start,
            cpu_seconds=time.process_time() - c_start,
            allow_land=allow_land,
            within_bounds=within_bounds,
        )
        return Mission(
            p,
            float(total_reduction(field, p, d_r)),
            d_r=d_r,
            v_r=v_r,
            method=method,
            seed=seed_i,
            field_name=field.name,
            history=history,
            info=info,
        )

    if method == "greedy":
        return finish(greedy_waypoints(field, s, e, n, d_r, v_r, allow_land=allow_land), None, {})
    if method == "random":
        rng = np.random.default_rng(ss)
        land = None if allow_land else field.land_at
        cands = np.stack(
            [
                random_feasible_mission(s, e, n, v_r, rng, bounds=bounds, land=land)
                for _ in range(restarts)
            ]
        )
        vals = total_reduction(field, cands, d_r)
        best = int(np.argmax(vals))
        return finish(
            cands[best], None, {"restarts": restarts, "mean_random": float(np.mean(vals))}
        )

    def run_chain(
        p0: FloatArray, chain_seed: np.random.SeedSequence, adaptive: bool, desc: str
    ) -> _ChainResult:
        return _anneal(
            field,
            p0,
            d_r,
            v_r,
            sched,
            chain_seed,
            adaptive=adaptive,
            within_bounds=within_bounds,
            allow_land=allow_land,
            incremental=incremental,
            progress=progress,
            desc=desc,
        )

    if method == "paper":
        repaired = 0
        if initial is None:
            p0 = straight_initial_guess(s, e, n, v_r)
            if not allow_land or within_bounds:
                # Algorithm 1's guess, with points on land (allow_land=False) or outside the
                # grid (within_bounds=True) moved to the nearest admissible grid node.
                fixed = repair_initial_guess(
                    field, p0, v_r, within_bounds=within_bounds, allow_land=allow_land
                )
                repaired = int(np.count_nonzero(np.any(fixed != p0, axis=1)))
                p0 = fixed
        else:
            p0 = np.array(initial, dtype=np.float64)
        _check_initial(field, p0, s, e, n, v_r, within_bounds, allow_land)
        res = run_chain(p0, ss, False, "SA (paper)")
        info = {
            "repaired_initial_points": repaired,
            "attempts": res.attempts,
            "proposals": res.proposals,
            "batched_attempts": res.batched_attempts,
            "schedule": asdict(sched),
            # Algorithm 1 returns its final state; the best state the chain visited is
            # reported beside it (not returned), for comparison.
            "best_seen_reduction": float(total_reduction(field, res.best, d_r)),
            "best_seen_waypoints": res.best.tolist(),
        }
        return finish(res.waypoints, res.history, info)

    # method == "adaptive": chain 0 from the greedy path, the others from randomised greedy ones.
    seeds = ss.spawn(chains + 1)
    rng = np.random.default_rng(seeds[-1])
    results: list[_ChainResult] = []
    values: list[float] = []
    for c in range(chains):
        if c == 0:
            p0 = greedy_waypoints(field, s, e, n, d_r, v_r, allow_land=allow_land)
        else:
            p0 = greedy_waypoints(
                field,
                s,
                e,
                n,
                d_r,
                v_r,
                allow_land=allow_land,
                rng=rng,
                alpha=ADAPTIVE_GREEDY_ALPHA,
            )
        _check_initial(field, p0, s, e, n, v_r, within_bounds, allow_land)
        res = run_chain(p0, seeds[c], True, f"SA (adaptive {c + 1}/{chains})")
        results.append(res)
        values.append(float(total_reduction(field, res.best, d_r)))
    best = int(np.argmax(values))
    res = results[best]
    info = {
        "attempts": sum(r.attempts for r in results),
        "chain_values": values,  # best state seen by each chain
        "chain_final_values": [float(total_reduction(field, r.waypoints, d_r)) for r in results],
        "best_chain": best,
        "chains": chains,
        "schedule": asdict(sched),
    }
    return finish(res.best, res.history, info)


def _check_initial(
    field: UncertaintyField,
    p: FloatArray,
    s: FloatArray,
    e: FloatArray,
    n: int,
    v_r: float,
    within_bounds: bool,
    allow_land: bool,
) -> None:
    if p.shape != (n, 2):
        raise ValueError(f"initial must have shape (n, 2) = {(n, 2)}; got {p.shape}")
    bad = constraint_violations(p, s, e, v_r)
    if within_bounds and not field.contains(p[1:-1]).all():
        bad.append("interior points outside the field's grid (within_bounds=True)")
    if not allow_land and field.land_at(p[1:-1]).any():
        bad.append("interior points on land (allow_land=False); pass an initial guess off land")
    if bad:
        raise ValueError("initial guess is not feasible: " + "; ".join(bad))
