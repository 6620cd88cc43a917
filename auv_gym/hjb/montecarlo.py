"""Batched Monte Carlo episodes on one leg, shared by the relative
(:mod:`auv_gym.hjb.relative.simulate`) and world-frame (:mod:`auv_gym.hjb.world.rollout`)
rollouts: the episodes' state, one step of the environments' dynamics
(:func:`auv_gym.dynamics.euler_maruyama_step`) and the end rule of ``AUVWaypoint-v0``."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from auv_gym.config import Physics
from auv_gym.dynamics import euler_maruyama_step


class Rollouts(NamedTuple):
    """Per-episode ``(n,)`` arrays: ``cost`` (eq. 9 on the discretised path, plus
    ``boundary_penalty`` if lost), ``time`` (the hitting or stopping time), ``reached`` /
    ``lost`` (the episode ended in the target ball / at ``r >= r_max``; neither: truncated)."""

    cost: np.ndarray
    time: np.ndarray
    reached: np.ndarray
    lost: np.ndarray

    @property
    def mean_cost(self) -> float:
        return float(np.mean(self.cost))

    @property
    def standard_error(self) -> float:
        """Standard error of :attr:`mean_cost` (sample std / sqrt(n))."""
        n = self.cost.size
        return float(np.std(self.cost, ddof=1) / math.sqrt(n)) if n > 1 else math.inf


class Episodes:
    """``n`` episodes from ``(x0, y0)`` with headings ``theta`` (a float or ``(n,)``) towards
    ``target``; :attr:`active` indexes those still running."""

    def __init__(self, n: int, x0: float, y0: float, theta: Any, target: tuple[float, float]):
        self.x = np.full(n, x0)
        self.y = np.full(n, y0)
        self.theta = np.broadcast_to(np.asarray(theta, dtype=np.float64), (n,)).copy()
        self.cost = np.zeros(n)
        self.time = np.zeros(n)
        self.reached = np.zeros(n, dtype=bool)
        self.lost = np.zeros(n, dtype=bool)
        self.active = np.arange(n)
        self.target = target

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, y, theta)`` of the active episodes."""
        a = self.active
        return self.x[a], self.y[a], self.theta[a]

    def step(
        self,
        state: tuple[np.ndarray, np.ndarray, np.ndarray],
        u: np.ndarray,
        current: tuple[Any, Any],
        noise: tuple[np.ndarray, np.ndarray],
        *,
        physics: Physics,
        sigma: float,
        dt: float,
    ) -> None:
        """Hold ``u`` over ``dt`` from ``state`` (:meth:`state`): charge ``(1 + eps u^2)
        dt``, make one Euler–Maruyama step in ``current`` on ``noise``, and end the
        episodes that reached the ball or ``r_max`` (charged ``boundary_penalty``)."""
        a = self.active
        self.cost[a] += (1.0 + physics.epsilon * u * u) * dt
        self.time[a] += dt
        xa, ya, ta = euler_maruyama_step(
            *state, u, current[0], current[1], noise[0], noise[1],
            v=physics.v, sigma=sigma, rho_min=physics.rho_min, dt=dt,
        )  # fmt: skip
        self.x[a], self.y[a], self.theta[a] = xa, ya, ta
        dist = np.hypot(self.target[0] - xa, self.target[1] - ya)
        hit = dist <= physics.delta
        out = ~hit & (dist >= physics.r_max)
        self.reached[a[hit]] = True
        self.lost[a[out]] = True
        self.cost[a[out]] += physics.boundary_penalty
        self.active = a[~(hit | out)]

    def result(self) -> Rollouts:
        return Rollouts(cost=self.cost, time=self.time, reached=self.reached, lost=self.lost)
