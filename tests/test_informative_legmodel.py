"""``LegModel``'s ``E[T]`` table is computed on first use only (a tracker that only steers
never pays its sparse solve), once, and equals the eagerly built table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.hjb import HJBConfig, HJBSolution, load_or_solve
from baselines.informative.paths import LegModel


def test_the_hitting_time_table_is_solved_on_first_use_once_and_unchanged(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    physics = InformativeConfig().physics
    sol = load_or_solve(HJBConfig.from_env_config(physics))
    eager = LegModel(sol, HJBSolution.from_tables(sol.config, sol.hitting_time(), sol.control))
    calls = []
    solve = HJBSolution.hitting_time
    monkeypatch.setattr(HJBSolution, "hitting_time", lambda self: calls.append(1) or solve(self))
    model = LegModel.for_physics(physics)
    model.control(np.array([0.5]), np.array([0.3]))
    assert calls == []  # steering needs no E[T]
    plan = np.array([[0.0, 0.0], [0.8, 0.1], [1.2, 0.7], [1.0, 1.5]])
    got = [model.path_time(plan), model.path_time(plan, first_phi=0.4)]
    assert calls == [1]
    assert got == [eager.path_time(plan), eager.path_time(plan, first_phi=0.4)]
    np.testing.assert_array_equal(model.times.value, eager.times.value)
    # E[T] of one leg flown head-on: about (length - delta) / v at this small noise
    cfg = sol.config
    straight = model.path_time(np.array([[0.0, 0.0], [1.0, 0.0]]), first_phi=0.0)
    assert straight == pytest.approx((1.0 - cfg.delta) / cfg.v, rel=0.05)
    assert math.isfinite(straight) and calls == [1]
