"""Monte Carlo of the HJB feedback in the world-frame kinematics (no currents).

Used to check that the tabulated feedback, applied with a zero-order hold of ``dt`` to
the Euler–Maruyama discretisation of eq. 3–5, achieves the cost ``V`` the solver
predicts (and so to choose the environment's step ``dt``). The physics is
:func:`auv_gym.dynamics.euler_maruyama_step` and :func:`auv_gym.dynamics.relative_coordinates`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_gym.dynamics import relative_coordinates
from auv_gym.hjb.montecarlo import Episodes, Rollouts
from auv_gym.hjb.relative.solution import HJBSolution
from auv_gym.validation import check_int, check_memory, check_range

#: Working memory of one episode in :func:`simulate_feedback` (state, noise, temporaries).
EPISODE_BYTES = 256
#: Largest working memory :func:`simulate_feedback` allocates.
MAX_ROLLOUT_BYTES = 2 * 2**30
#: Most time steps of one :func:`simulate_feedback` call (``ceil(max_time / dt)``).
MAX_STEPS = 10**7


def _checked(
    r0: Any, phi0: Any, n_episodes: Any, dt: Any, rng: Any, max_time: Any, sigma: Any
) -> tuple[float, float, float, float, float | None, int]:
    """:func:`simulate_feedback`'s arguments checked (``ValueError`` naming the argument),
    the caps applied before anything is allocated."""
    r0, phi0 = check_range("r0", r0, 0.0, None, lo_open=True), check_range("phi0", phi0)
    dt = check_range("dt", dt, 0.0, None, lo_open=True)
    max_time = check_range("max_time", max_time, 0.0, None, lo_open=True)
    sig = None if sigma is None else check_range("sigma", sigma, 0.0, None)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
    n = check_int("n_episodes", n_episodes, 1)
    check_memory("n_episodes", EPISODE_BYTES * n, MAX_ROLLOUT_BYTES,
                 f"{n} episodes x {EPISODE_BYTES} bytes of state and noise")  # fmt: skip
    if math.ceil(max_time / dt) > MAX_STEPS:
        raise ValueError(
            f"max_time / dt must be at most {MAX_STEPS:g} steps; got {max_time:g} / {dt:g}"
        )
    return r0, phi0, dt, max_time, sig, n


def simulate_feedback(
    solution: HJBSolution,
    r0: float,
    phi0: float,
    *,
    n_episodes: int,
    dt: float,
    rng: np.random.Generator,
    max_time: float = 60.0,
    sigma: float | None = None,
) -> Rollouts:
    """Roll out ``u = solution.control_at(r, phi)`` from ``(r0, phi0)``, batched.

    The vehicle starts at the origin with heading ``-phi0`` and the target at ``(r0, 0)``,
    so the first observation is ``(r0, phi0)``. Each step of ``dt`` holds the control, adds
    ``(1 + epsilon u^2) dt`` to the cost and makes one Euler–Maruyama step; an episode ends
    after the step that brings ``r <= delta`` (reached) or ``r >= r_max`` (lost, plus
    ``boundary_penalty``), as in ``AUVWaypoint-v0``. ``sigma`` defaults to the solution's.

    ``r0 > 0``, ``phi0``, ``dt > 0``, ``max_time > 0`` and ``sigma >= 0`` are finite reals
    (NumPy scalars included); ``n_episodes`` is capped by :data:`MAX_ROLLOUT_BYTES` and
    ``max_time / dt`` by :data:`MAX_STEPS`, both before anything is allocated. Bad values
    raise ``ValueError`` naming the argument.
    """
    cfg = solution.config
    r0, phi0, dt, max_time, noise_sigma, n = _checked(
        r0, phi0, n_episodes, dt, rng, max_time, sigma
    )
    sig = cfg.sigma if noise_sigma is None else noise_sigma
    episodes = Episodes(n, 0.0, 0.0, -float(phi0), (r0, 0.0))
    for _ in range(int(math.ceil(max_time / dt))):
        if episodes.active.size == 0:
            break
        state = episodes.state()
        r, phi = relative_coordinates(*state, r0, 0.0)
        u = np.clip(solution.control_at(r, phi), -1.0, 1.0)
        noise = rng.standard_normal((2, episodes.active.size))
        episodes.step(state, u, (0.0, 0.0), (noise[0], noise[1]), physics=cfg, sigma=sig, dt=dt)
    return episodes.result()
