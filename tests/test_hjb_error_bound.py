"""``error_bound`` of the relative HJB solution and of a world-frame leg is a bound on the
iteration error ``max |V - V*|``: checked against the converged solution (policy
iteration, exact to round-off; a leg solved to ``tol=1e-12``) for several methods and
tolerances. Before, it was ``change * lam / (1 - lam)`` with ``lam`` a measured
contraction factor: value iteration at ``tol=0.01`` on the default grid is 20.8 off and
reported 1.2, Gauss-Seidel at ``tol=0.1`` 21.8 off and reported 1.5, a leg at
``tol=1.0`` 6.0 off and reported 4.0."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auv_gym.hjb import HJBConfig, HJBSolution, solve_hjb
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.hjb.world.solver import solve_leg

GRID = HJBConfig(n_r=30, n_phi=32, n_controls=11)


@pytest.fixture(scope="module")
def converged() -> HJBSolution:
    return solve_hjb(GRID, method="policy_iteration")


def _sup_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)))


def test_policy_iteration_reports_a_round_off_bound(converged: HJBSolution) -> None:
    assert 0.0 < converged.error_bound < 1e-8


@pytest.mark.parametrize("method", ["value_iteration", "gauss_seidel"])
@pytest.mark.parametrize("tol", [1.0, 0.1, 1e-2, 1e-4, 1e-8])
def test_the_bound_covers_the_true_error(converged: HJBSolution, method: str, tol: float) -> None:
    """``|V - V_ref| <= bound + bound_ref`` (both bound their distance to ``V*``); for
    tight tolerances the bound is also close to the error (within 5 %: value iteration
    from ``V = 0`` stays below ``V*`` and the greedy policy's value is just above it)."""
    sol = solve_hjb(GRID.replace(tol=tol), method=method)
    err = _sup_error(sol.value, converged.value)
    assert err <= sol.error_bound + converged.error_bound, (err, sol.error_bound)
    if tol <= 1e-4:
        assert sol.error_bound <= 1.05 * err + 2 * converged.error_bound, (err, sol.error_bound)


@pytest.mark.parametrize(("method", "tol"), [("value_iteration", 0.01), ("gauss_seidel", 0.1)])
def test_the_quoted_loose_solves_on_the_default_grid(method: str, tol: float) -> None:
    ref = solve_hjb(HJBConfig(), method="policy_iteration")
    sol = solve_hjb(HJBConfig(tol=tol), method=method)
    err = _sup_error(sol.value, ref.value)
    assert err > 20.0  # the case of the report
    assert err <= sol.error_bound + ref.error_bound, (err, sol.error_bound)


def test_the_bound_survives_a_save_and_load(tmp_path: Path) -> None:
    sol = solve_hjb(GRID.replace(tol=0.1), method="gauss_seidel")
    back = HJBSolution.load(sol.save(tmp_path / "s.npz"))
    assert back.error_bound == sol.error_bound


LEG = {"h": 0.05, "n_theta": 16, "margin": 0.3, "coarse_to_fine": False}
START, TARGET = (0.0, 0.0), (0.5, 0.2)


@pytest.fixture(scope="module")
def leg_ref() -> LegSolution:
    return solve_leg(HJBConfig(), START, TARGET, tol=1e-12, max_sweeps=100_000, **LEG)


@pytest.mark.parametrize("tol", [1.0, 0.3, 1e-2, 1e-4])
def test_a_legs_bound_covers_its_true_error(leg_ref: LegSolution, tol: float) -> None:
    leg = solve_leg(HJBConfig(), START, TARGET, tol=tol, **LEG)
    err = _sup_error(leg.value, leg_ref.value)
    assert err <= leg.error_bound + leg_ref.error_bound, (err, leg.error_bound)
    assert leg_ref.error_bound < 1e-6
    if tol <= 1e-4:  # informative where the solve is converged
        assert leg.error_bound < 0.5
