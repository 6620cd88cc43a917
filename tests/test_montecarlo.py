"""The shared Monte Carlo step (auv_gym.hjb.montecarlo) against closed forms: without
noise, control or current a vehicle runs straight at speed v, so the step it reaches the
ball or r_max, its time and its cost are known exactly."""

from __future__ import annotations

import math

import numpy as np

from auv_gym.config import Physics
from auv_gym.hjb.montecarlo import Episodes

PHYS = Physics(v=0.15, delta=0.1, r_max=1.0, boundary_penalty=100.0, epsilon=0.1)
DT = 0.02


def _run(theta: np.ndarray, u: float, max_steps: int = 10_000) -> Episodes:
    ep = Episodes(theta.size, 0.0, 0.0, theta, (0.5, 0.0))
    zero = np.zeros(theta.size)
    for _ in range(max_steps):
        if ep.active.size == 0:
            break
        state = ep.state()
        k = ep.active.size
        ep.step(state, np.full(k, u), (0.0, 0.0), (zero[:k], zero[:k]),
                physics=PHYS, sigma=0.0, dt=DT)  # fmt: skip
    return ep


def test_straight_runs_reach_and_are_lost_at_the_closed_form_step() -> None:
    # theta = 0 heads at the target 0.5 away; theta = pi heads away from it.
    ep = _run(np.array([0.0, math.pi]), u=0.0)
    hit_steps = math.ceil((0.5 - PHYS.delta) / (PHYS.v * DT) - 1e-9)
    lost_steps = math.ceil((PHYS.r_max - 0.5) / (PHYS.v * DT) - 1e-9)
    res = ep.result()
    assert res.reached.tolist() == [True, False] and res.lost.tolist() == [False, True]
    np.testing.assert_allclose(res.time, [hit_steps * DT, lost_steps * DT], rtol=1e-12)
    np.testing.assert_allclose(res.cost, [hit_steps * DT, lost_steps * DT + 100.0], rtol=1e-12)


def test_a_held_control_is_charged_one_plus_eps_u_squared_per_unit_time() -> None:
    ep = _run(np.array([math.pi / 2]), u=0.5, max_steps=7)  # still running after 7 steps
    res = ep.result()
    assert not res.reached[0] and not res.lost[0]
    np.testing.assert_allclose(res.cost, [7 * DT * (1.0 + PHYS.epsilon * 0.25)], rtol=1e-12)
    # The heading turns at u / rho_min.
    np.testing.assert_allclose(ep.theta, [math.pi / 2 + 7 * DT * 0.5 / PHYS.rho_min], rtol=1e-12)
