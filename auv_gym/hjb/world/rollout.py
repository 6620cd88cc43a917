"""Monte Carlo of world-frame feedbacks on one leg, on common noise (docs/MODEL.md §5).

Policies are compared *paired*: every policy sees the same Brownian increments, drawn
once by :func:`leg_noise`, so their cost difference has a far smaller spread than either
cost. The physics is :func:`auv_gym.dynamics.euler_maruyama_step` (the environments'),
with the current evaluated at the start of each step, and the episode ends as in
``AUVWaypoint-v0``: after the step that brings the distance to the target to ``<= delta``
(reached) or ``>= r_max`` (lost, plus ``boundary_penalty``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from auv_gym.dynamics import relative_coordinates
from auv_gym.hjb.montecarlo import Episodes, Rollouts
from auv_gym.hjb.relative.config import HJBConfig

#: ``policy(x, y, theta) -> u`` on ``(n,)`` arrays.
WorldPolicy = Callable[..., np.ndarray]
CurrentFn = Callable[[np.ndarray, np.ndarray], tuple[Any, Any]]


def leg_noise(rng: np.random.Generator, n_episodes: int, max_time: float, dt: float) -> np.ndarray:
    """``(n_steps, 2, n_episodes)`` standard normal draws, ``n_steps = ceil(max_time / dt)``."""
    n_steps = int(math.ceil(max_time / dt - 1e-9))
    return rng.standard_normal((n_steps, 2, n_episodes))


def rollout_leg(
    policy: WorldPolicy,
    config: HJBConfig,
    start: Any,
    target: Any,
    heading: Any,
    noise: np.ndarray,
    *,
    dt: float = 0.02,
    current: CurrentFn | None = None,
    relative: bool = False,
) -> Rollouts:
    """Roll ``policy`` out from ``start`` with heading(s) ``heading`` on ``noise``.

    ``noise`` is ``(n_steps, 2, n)`` from :func:`leg_noise`; ``heading`` a float or
    ``(n,)``. With ``relative=True`` the policy is called as ``policy(r, phi)`` (the
    paper's feedback), else as ``policy(x, y, theta)``. Controls are clipped to
    ``[-1, 1]`` and held over each step of ``dt``.
    """
    n_steps, _, n = noise.shape
    sx, sy = (float(c) for c in start)
    tx, ty = (float(c) for c in target)
    episodes = Episodes(n, sx, sy, heading, (tx, ty))
    for step in range(n_steps):
        active = episodes.active
        if active.size == 0:
            break
        state = episodes.state()
        if relative:
            r, phi = relative_coordinates(*state, tx, ty)
            u = np.clip(policy(r, phi), -1.0, 1.0)
        else:
            u = np.clip(policy(*state), -1.0, 1.0)
        flow = (0.0, 0.0) if current is None else current(state[0], state[1])
        draws = (noise[step, 0, active], noise[step, 1, active])
        episodes.step(state, u, flow, draws, physics=config, sigma=config.sigma, dt=dt)
    return episodes.result()


class PairedDifference(NamedTuple):
    """Mean of ``cost_a - cost_b`` over paired episodes, its standard error, and the
    relative difference ``mean / mean(cost_b)``."""

    mean: float
    standard_error: float
    relative: float


def paired_difference(cost_a: np.ndarray, cost_b: np.ndarray) -> PairedDifference:
    """Paired comparison of two ``(n,)`` cost arrays from the same noise."""
    diff = np.asarray(cost_a, dtype=np.float64) - np.asarray(cost_b, dtype=np.float64)
    n = diff.size
    se = float(np.std(diff, ddof=1) / math.sqrt(n)) if n > 1 else math.inf
    mean = float(np.mean(diff))
    return PairedDifference(mean, se, mean / float(np.mean(cost_b)))
