"""Plans for the ``AUVInformative-v0`` baselines (MODEL.md §6).

- :func:`paper_plan` -- the paper's decoupled plan, ``plan_waypoints(method="paper")``
  (off land, as the env fails on land).
- :func:`adaptive_plan` -- the decoupled method with the stronger ``"adaptive"`` planner.
- :func:`plan_budgeted` -- the budget-aware planner: simulated annealing over waypoint
  polylines that maximises *this env's* objective, the information measured along the
  straight segments (:func:`~baselines.informative.paths.information_along`), subject to
  the time budget with a margin on the expected flight time (``E[T]`` per leg from the HJB
  feedback, :class:`~baselines.informative.paths.LegModel`), no land between the harbours
  and staying in the box. Moves: shift a waypoint, insert one, delete one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.planning import plan_waypoints
from baselines.informative.guard import GUARD, TimeRule
from baselines.informative.paths import (
    CLEARANCE,
    FloatArray,
    LegModel,
    crosses_land,
    information_along,
    land_distance,
    meets_land,
    sample_polyline,
)

#: Samples along a candidate path in the planner (coarser than the env: speed).
PLAN_SPACING = 0.02
#: Shortest leg of a budget-aware plan (map units): the feedback hands over inside the
#: delta-ball, so legs much shorter than ``D_R`` only add turns.
MIN_LEG = 0.3
#: Most waypoints of a budget-aware plan.
MAX_WAYPOINTS = 60
#: The adaptive plan's drift clearance on its way into a dock, within ``2 harbour`` of it
#: (map units; :data:`~baselines.informative.paths.DEPART` is 0.15): on the coastal
#: random-1 mission of ``informative-v2`` its last leg, 1.19 long, kept 0.17 off the
#: coast 0.25 from the dock, and the cross current set 2 of the 32 suite episodes and
#: 4 of 96 fresh ones aground east of the harbour.
DOCK_CLEARANCE = 0.2


def paper_plan(
    field: Any, start: FloatArray, end: FloatArray, seed: int = 0, harbour: float = 0.2
) -> FloatArray:
    """The paper's 15 waypoints (Algorithm 1, D_R = 0.3, V_R = 2), interior points off
    land, made flyable (:func:`clear_of_land`, ``harbour`` the env's harbour radius)."""
    plan = plan_waypoints(field, start, end, method="paper", seed=seed, allow_land=False)
    return clear_of_land(field, plan.waypoints, harbour)


def adaptive_plan(
    field: Any, start: FloatArray, end: FloatArray, seed: int = 0, harbour: float = 0.2
) -> FloatArray:
    """The stronger decoupled plan: ``plan_waypoints(method="adaptive")`` (8 adaptive-step
    chains, best kept), 15 waypoints, interior points off land, made flyable, and into a
    dock from its water side (:func:`dock_approach`)."""
    plan = plan_waypoints(field, start, end, method="adaptive", seed=seed, allow_land=False)
    return dock_approach(field, clear_of_land(field, plan.waypoints, harbour), harbour)


def dock_approach(field: Any, plan: FloatArray, harbour: float) -> FloatArray:
    """``plan`` with one more waypoint before its end where its last leg comes within
    :data:`DOCK_CLEARANCE` of land near the end (:func:`~baselines.informative.paths.meets_land`
    with that ``depart``): ``2 harbour`` from the end, in the one of 72 directions with the
    most water (the largest land distance, inside the box) whose two legs keep their drift
    clearance. Unchanged where the last leg is clear, or no direction fits."""
    ends = plan[[0, -1]]
    if not meets_land(field, plan[-2:], ends, harbour, PLAN_SPACING, DOCK_CLEARANCE):
        return plan
    angle = np.arange(72) * (2.0 * np.pi / 72)
    cand = plan[-1] + 2.0 * harbour * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    inside = field.contains(cand)
    water = np.where(inside, land_distance(field, np.where(inside[:, None], cand, plan[-1])), -1.0)
    for k in np.argsort(-water, kind="stable"):
        legs = np.stack([plan[-2], cand[k], plan[-1]])
        if inside[k] and not meets_land(field, legs, ends, harbour, PLAN_SPACING):
            return np.concatenate([plan[:-1], cand[k][None], plan[-1:]])
    return plan


def clear_of_land(field: Any, plan: FloatArray, harbour: float) -> FloatArray:
    """A decoupled plan the tracker can fly: interior waypoints within :data:`CLEARANCE` of
    land dropped (reaching one, the vehicle hits the coast), then each leg that comes
    within its drift clearance of land outside the harbours
    (:func:`~baselines.informative.paths.meets_land`) replaced by its
    :func:`land_free_detour` (kept if there is none). Unchanged where the plan is clear."""
    ends = plan[[0, -1]]
    keep = [plan[0]]
    for p in plan[1:-1]:
        if not crosses_land(field, p[None], ends, harbour, CLEARANCE):
            keep.append(p)
    keep.append(plan[-1])
    out = [plan[:1]]
    for a, b in zip(keep[:-1], keep[1:], strict=True):
        leg = np.stack([a, b])
        if meets_land(field, leg, ends, harbour, PLAN_SPACING):
            try:
                leg = land_free_detour(field, a, b, harbour, ends=ends)
            except ValueError:
                pass
        out.append(leg[1:])
    return np.concatenate(out)


def land_free_detour(
    field: Any, start: FloatArray, end: FloatArray, harbour: float, ends: Any = None
) -> FloatArray:
    """``[start, m, end]`` with ``m`` the midpoint moved sideways by the least offset (0.05
    steps, either side) that keeps both legs off land; ``[start, end]`` if that already is.
    ``ends``: the harbours where land is water (default ``start`` and ``end``)."""
    straight = np.stack([start, end])
    ends = straight if ends is None else np.asarray(ends)
    if not meets_land(field, straight, ends, harbour, PLAN_SPACING):
        return straight
    d = end - start
    normal = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-12)
    for off in np.arange(0.05, 3.0, 0.05):
        for sign in (1.0, -1.0):
            p = np.stack([start, 0.5 * (start + end) + sign * off * normal, end])
            if not meets_land(field, p, ends, harbour, PLAN_SPACING):
                return p
    raise ValueError("no land-free detour with one waypoint between start and end")


class _Objective:
    """Information along a path if it is feasible, else ``-inf``."""

    def __init__(
        self,
        field: Any,
        config: InformativeConfig,
        model: LegModel,
        rule: TimeRule,
        budget: float,
    ) -> None:
        self.field, self.config, self.model = field, config, model
        self.rule, self.budget = rule, budget

    def time(self, p: FloatArray) -> float:
        return float(self.rule.need(self.model.path_time(p)))

    def __call__(self, p: FloatArray) -> float:
        if len(p) > MAX_WAYPOINTS or (
            len(p) > 2 and np.hypot(*np.diff(p, axis=0).T).min() < MIN_LEG
        ):
            return -math.inf
        if self.time(p) > self.budget:
            return -math.inf
        harbour = self.config.harbour_radius
        if meets_land(self.field, p, p[[0, -1]], harbour, PLAN_SPACING):
            return -math.inf
        samples = sample_polyline(p, PLAN_SPACING)
        return information_along(self.field, samples, self.config.d_r)[0]


def _propose(p: FloatArray, rng: np.random.Generator, step: float) -> FloatArray:
    """Shift an interior waypoint, insert one on a random leg, or delete one."""
    move = rng.random()
    n = len(p)
    if move < 0.5 and n > 2:
        q = p.copy()
        q[rng.integers(1, n - 1)] += rng.normal(0.0, step, 2)
        return q
    if move < 0.8 or n <= 2:
        i = int(rng.integers(0, n - 1))
        mid = 0.5 * (p[i] + p[i + 1]) + rng.normal(0.0, 2 * step, 2)
        return np.insert(p, i + 1, mid, axis=0)
    return np.delete(p, int(rng.integers(1, n - 1)), axis=0)


def plan_budgeted(
    field: Any,
    start: FloatArray,
    end: FloatArray,
    config: InformativeConfig,
    model: LegModel,
    *,
    seed: int = 0,
    iterations: int = 3000,
    rule: TimeRule = GUARD,
    initial: FloatArray | None = None,
    budget: float | None = None,
) -> FloatArray:
    """The budget-aware plan: waypoints ``(m, 2)`` from ``start`` to ``end``.

    A path is feasible when ``rule.need(E[T]) <= budget`` (the trackers' late-skip rule,
    so that the guard skips nothing on a typical flight; ``budget`` default
    ``config.time_budget``, a calibration passes a smaller one,
    :func:`baselines.informative.evaluate.calibrated_plan`). Annealing from ``initial`` (default
    :func:`land_free_detour`; the paper's plan is a good one when it fits) with the
    temperature falling geometrically from 0.3 to 1e-3 and the step from 0.3 to 0.03;
    the best feasible path seen is returned.
    """
    rng = np.random.default_rng(seed)
    f = _Objective(field, config, model, rule, config.time_budget if budget is None else budget)
    p = land_free_detour(field, start, end, config.harbour_radius) if initial is None else initial
    cur = f(p)
    if not math.isfinite(cur):
        raise ValueError(
            f"the initial path does not fit the budget: E[T] with margin {f.time(p):.4g} > "
            f"the budget {f.budget:g} (or it crosses land)"
        )
    best, best_val = p, cur
    for it in range(iterations):
        frac = it / max(iterations - 1, 1)
        temp = 0.3 * (1e-3 / 0.3) ** frac
        step = 0.3 * (0.1) ** frac
        q = _propose(p, rng, step)
        val = f(q)
        if val >= cur or (math.isfinite(val) and rng.random() < math.exp((val - cur) / temp)):
            p, cur = q, val
            if cur > best_val:
                best, best_val = p, cur
    return best
