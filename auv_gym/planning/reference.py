"""The reference chain: Algorithm 1 with ``R_tot`` re-evaluated in full at every attempt.

The same chain as :func:`~auv_gym.planning.anneal.anneal` (same random numbers, moves,
constraints and levels, from :mod:`~auv_gym.planning.chain`), sequential and O(N²) per
attempt through :func:`~auv_gym.planning.objective.total_reduction`: the oracle the tests
and ``scripts/bench_planning.py`` compare the incremental chain against
(``plan_waypoints(..., incremental=False)``).
"""

from __future__ import annotations

import math

import numpy as np

from auv_gym.fields import UncertaintyField
from auv_gym.planning.chain import ChainResult, Constraints, Cooling, Proposer, as_path
from auv_gym.planning.mission import AnnealingSchedule
from auv_gym.planning.objective import FloatArray, total_reduction


def anneal_reference(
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
    progress: bool = False,
    desc: str = "annealing",
) -> ChainResult:
    """One chain of Algorithm 1 from ``initial`` ``(N, 2)``; arguments as for
    :func:`~auv_gym.planning.anneal.anneal`. Every attempt evaluates ``R_tot`` of the
    trial path in full and accepts when ``exp((R_new - R_cur) / tau) > U[0, 1)``."""
    if initial.shape[0] < 3:
        return ChainResult.unmoved(initial)
    moves = Proposer(seed, initial.shape[0], Constraints(field, v_r, within_bounds, allow_land))
    cool = Cooling(schedule, v_r, adaptive, progress, desc)
    pts = initial.copy()
    xs: list[float] = initial[:, 0].tolist()
    ys: list[float] = initial[:, 1].tolist()
    value = float(total_reduction(field, pts, d_r))
    best_value, best = value, pts.copy()
    while cool.begin_attempt(-value):
        i, px, py, u = moves.move(xs, ys, cool.std)
        trial = pts.copy()
        trial[i] = (px, py)
        new = float(total_reduction(field, trial, d_r))
        d = new - value
        accepted = d >= 0.0 or math.exp(d / cool.tau) > u
        if accepted:
            xs[i], ys[i] = px, py
            pts, value = trial, new
            if value > best_value:
                best_value, best = value, pts.copy()
        cool.count(1, accepted)
    history = cool.close(-value)
    return ChainResult(as_path(xs, ys, initial), history, cool.attempts, moves.proposals, 0, best)
