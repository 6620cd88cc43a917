"""Kushner–Dupuis chain and HJB solvers (auv_gym.hjb), each against something independent."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import auv_gym.hjb.relative.solvers as solvers
from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig, HJBSolution, evaluate_policy, solve_hjb
from auv_gym.hjb.relative.chain import (
    control_set,
    control_split,
    phi_grid,
    policy_system,
    r_grid,
    transitions,
)
from auv_gym.hjb.relative.policy import nested_dissection_order
from auv_gym.hjb.relative.solvers import bellman_candidates

SMALL = HJBConfig(n_r=24, n_phi=16, n_controls=21)


@pytest.fixture(scope="module")
def small() -> HJBSolution:
    return solve_hjb(SMALL)


@pytest.fixture(scope="module")
def medium() -> HJBSolution:
    return solve_hjb(HJBConfig(n_r=60, n_phi=64))


def _paper_drift(r: np.ndarray, phi: np.ndarray, u: np.ndarray, c: HJBConfig) -> tuple:
    """Eq. 14-15 written out here, independently of auv_gym.dynamics."""
    return -c.v * np.cos(phi) + c.sigma**2 / (2 * r), c.v / r * np.sin(phi) - u / c.rho_min


def _random_states(c: HJBConfig, n: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    r = rng.uniform(c.delta, c.r_max, n)
    phi = rng.uniform(-np.pi, np.pi, n)
    u = rng.choice(control_set(c), n)
    return r, phi, u


# -- config -----------------------------------------------------------------------------------
def test_config_defaults_are_the_papers_and_the_chosen_grid() -> None:
    c = HJBConfig()
    assert (c.v, c.sigma, c.epsilon, c.rho_min) == (0.15, 0.05, 0.1, 0.15)
    assert (c.delta, c.r_max, c.boundary_penalty) == (0.1, 3.5, 100.0)
    assert (c.n_r, c.n_phi, c.n_controls, c.tol) == (120, 128, 41, 1e-10)
    u = control_set(c)
    assert u[0] == -1.0 and u[-1] == 1.0 and u[20] == 0.0 and np.allclose(np.diff(u), 0.05)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("sigma", 0.0),
        ("v", -1.0),
        ("n_phi", 15),
        ("n_controls", 40),
        ("n_r", 1),
        ("r_max", 0.05),
        ("tol", 0.0),
        ("epsilon", float("nan")),
    ],
)
def test_config_rejects_bad_values_naming_the_field(field: str, value: Any) -> None:
    with pytest.raises(ValueError, match=field):
        HJBConfig(**{field: value})


def test_from_env_config_copies_the_physics() -> None:
    env = AUVConfig(sigma=0.25, delta=0.2, r_max=4.0, epsilon=0.3, v=0.2)
    c = HJBConfig.from_env_config(env, n_r=30)
    assert (c.sigma, c.delta, c.r_max, c.epsilon, c.v, c.n_r) == (0.25, 0.2, 4.0, 0.3, 0.2, 30)
    assert c.n_phi == 128
    with pytest.raises(ValueError, match="n_grid"):
        HJBConfig.from_env_config(env, n_grid=3)


# -- chain ------------------------------------------------------------------------------------
def test_transition_probabilities_are_nonnegative_sum_to_one_with_positive_dt() -> None:
    for c in (HJBConfig(), SMALL, HJBConfig(sigma=0.25, n_r=10, n_phi=8)):
        r, phi = np.meshgrid(r_grid(c)[1:-1], phi_grid(c), indexing="ij")
        tr = transitions(c, r[None], phi[None], control_set(c)[:, None, None])
        probs = np.stack([tr.r_plus, tr.r_minus, tr.phi_plus, tr.phi_minus])
        assert np.all(probs >= 0.0)
        np.testing.assert_allclose(probs.sum(axis=0), 1.0, rtol=0, atol=1e-14)
        assert np.all(tr.dt > 0.0) and np.all(np.isfinite(tr.dt))


def test_chain_is_locally_consistent_with_eq_17() -> None:
    """E[dx] = b dt exactly; E[dx^2] = a dt + |b| h dt (= a dt + O(h dt)); no cross term."""
    c = HJBConfig()
    r, phi, u = _random_states(c, 5000)
    tr = transitions(c, r, phi, u)
    b_r, b_phi = _paper_drift(r, phi, u, c)
    h_r, h_p = c.h_r, c.h_phi
    np.testing.assert_allclose(h_r * (tr.r_plus - tr.r_minus), b_r * tr.dt, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(
        h_p * (tr.phi_plus - tr.phi_minus), b_phi * tr.dt, rtol=1e-12, atol=1e-16
    )
    m2_r = h_r**2 * (tr.r_plus + tr.r_minus)
    m2_p = h_p**2 * (tr.phi_plus + tr.phi_minus)
    np.testing.assert_allclose(m2_r, (c.sigma**2 + np.abs(b_r) * h_r) * tr.dt, rtol=1e-12)
    np.testing.assert_allclose(m2_p, (c.sigma**2 / r**2 + np.abs(b_phi) * h_p) * tr.dt, rtol=1e-12)
    # The O(h dt) part vanishes under refinement: relative to a dt it is |b| h / a.
    fine = c.replace(n_r=4 * c.n_r, n_phi=4 * c.n_phi)
    tr_f = transitions(fine, r, phi, u)
    err = np.abs(fine.h_r**2 * (tr_f.r_plus + tr_f.r_minus) / tr_f.dt - c.sigma**2)
    assert np.max(err) <= 0.26 * np.max(np.abs(m2_r / tr.dt - c.sigma**2))


def test_vectorised_bellman_operator_matches_a_direct_sum_over_neighbours() -> None:
    c = SMALL
    rng = np.random.default_rng(1)
    value = rng.uniform(0, 50, (c.n_r + 1, c.n_phi))
    value[0], value[-1] = 0.0, c.boundary_penalty
    cand = bellman_candidates(control_split(c), value)
    r, phi = r_grid(c), phi_grid(c)
    for k, u in enumerate(control_set(c)):
        for i in range(1, c.n_r):
            for j in range(c.n_phi):
                tr = transitions(c, r[i], phi[j], u)
                direct = (
                    tr.r_plus * value[i + 1, j]
                    + tr.r_minus * value[i - 1, j]
                    + tr.phi_plus * value[i, (j + 1) % c.n_phi]
                    + tr.phi_minus * value[i, (j - 1) % c.n_phi]
                    + (1 + c.epsilon * u * u) * tr.dt
                )
                assert cand[k, i - 1, j] == pytest.approx(float(direct), rel=1e-12, abs=1e-12)


def test_policy_matrix_is_q_times_identity_minus_p() -> None:
    c = SMALL
    rng = np.random.default_rng(2)
    control = rng.uniform(-1, 1, (c.n_r - 1, c.n_phi))
    a, rhs = policy_system(c, control)
    tr = transitions(c, r_grid(c)[1:-1, None], phi_grid(c)[None], control)
    q = 1 / tr.dt
    np.testing.assert_allclose(a.diagonal(), q.ravel(), rtol=1e-14)
    # Row sums of Q(I - P) are Q times the probability of stepping onto a boundary row.
    to_boundary = np.zeros_like(q)
    to_boundary[0] += tr.r_minus[0]
    to_boundary[-1] += tr.r_plus[-1]
    np.testing.assert_allclose(a @ np.ones(a.shape[0]), (q * to_boundary).ravel(), atol=1e-9)
    expected_rhs = 1 + c.epsilon * control**2
    expected_rhs[-1] += q[-1] * tr.r_plus[-1] * c.boundary_penalty
    np.testing.assert_allclose(rhs, expected_rhs.ravel(), rtol=1e-13)


def test_nested_dissection_order_is_a_permutation() -> None:
    for shape in ((1, 4), (7, 16), (23, 30)):
        perm = nested_dissection_order(*shape)
        assert np.array_equal(np.sort(perm), np.arange(shape[0] * shape[1]))


# -- solutions --------------------------------------------------------------------------------
def test_solution_satisfies_the_discrete_bellman_equation_by_brute_force(
    small: HJBSolution,
) -> None:
    c = small.config
    v = small.value
    r, phi = np.meshgrid(r_grid(c)[1:-1], phi_grid(c), indexing="ij")
    best = np.full(r.shape, np.inf)
    for u in control_set(c):
        tr = transitions(c, r, phi, u)
        rhs = (
            tr.r_plus * v[2:]
            + tr.r_minus * v[:-2]
            + tr.phi_plus * np.roll(v[1:-1], -1, axis=1)
            + tr.phi_minus * np.roll(v[1:-1], 1, axis=1)
            + (1 + c.epsilon * u * u) * tr.dt
        )
        best = np.minimum(best, rhs)
    np.testing.assert_allclose(best, v[1:-1], rtol=0, atol=1e-10)
    assert np.all(v[0] == 0.0) and np.all(v[-1] == c.boundary_penalty)
    assert small.residual < 1e-10


@pytest.mark.parametrize("config", [SMALL, HJBConfig(n_r=16, n_phi=12, sigma=0.25)])
def test_all_methods_reach_the_same_fixed_point(config: HJBConfig) -> None:
    sols = {m: solve_hjb(config, method=m) for m in solvers.METHODS}
    ref = sols["policy_iteration"].value
    for m, s in sols.items():
        assert np.max(np.abs(s.value - ref)) < 1e-8, m
        assert s.residual < config.tol * 10, m
    gs, jac = sols["gauss_seidel"], sols["value_iteration"]
    assert gs.iterations < jac.iterations
    assert jac.history[-1] < config.tol <= jac.history[-2]


def test_coarse_grid_start_reaches_the_same_fixed_point(
    monkeypatch: pytest.MonkeyPatch, medium: HJBSolution
) -> None:
    monkeypatch.setattr(solvers, "COARSE_START_NODES", 100)
    lines: list[str] = []
    warm = solve_hjb(medium.config, progress=lines.append)
    assert any("start from 30x32" in line for line in lines)
    assert any("approximate evaluation" in line for line in lines)  # optimistic steps ran
    assert "exact evaluation, 0 controls changed" in lines[-1]
    assert np.max(np.abs(warm.value - medium.value)) < 1e-9


def test_value_iteration_reports_progress_and_refuses_too_few_iterations() -> None:
    lines: list[str] = []
    solve_hjb(SMALL, method="gauss_seidel", progress=lines.append)
    assert lines and "change" in lines[-1]
    with pytest.raises(RuntimeError, match="did not reach"):
        solve_hjb(SMALL, method="value_iteration", max_iterations=5)
    with pytest.raises(ValueError, match="method"):
        solve_hjb(SMALL, method="newton")


def test_value_and_control_are_symmetric_in_phi(medium: HJBSolution) -> None:
    c = medium.config
    mirror = (-np.arange(c.n_phi)) % c.n_phi  # index of -phi_j
    np.testing.assert_allclose(medium.value, medium.value[:, mirror], rtol=0, atol=1e-9)
    # u(r, -phi) = -u(r, phi) except at phi = -pi, where turning either way is optimal.
    u = medium.control
    np.testing.assert_array_equal(u[:, 1:], -u[:, mirror][:, 1:])
    assert np.all(u[1:-1, c.n_phi // 2] == 0.0)  # heading at the target: go straight
    assert np.all(np.abs(u[1:-1, 0]) == 1.0)  # pointing away: turn hard one way


def test_value_grows_with_the_viewing_angle(medium: HJBSolution) -> None:
    c = medium.config
    half = medium.value[:, c.n_phi // 2 :]  # phi = 0 .. pi - h
    half = np.concatenate([half, medium.value[:, :1]], axis=1)  # ... and pi
    rows = (medium.r >= 2 * c.rho_min) & (medium.r < c.r_max)
    assert np.all(np.diff(half[rows], axis=1) > 0.0)
    # The straight-line time plus the time to turn by |phi| is a lower bound up to noise.
    lower = (medium.r[:, None] - c.delta) / c.v
    assert np.all(medium.value[rows] >= 0.95 * lower[rows])


def test_value_at_phi_zero_tends_to_straight_line_time_as_noise_vanishes() -> None:
    """sigma -> 0 at phi = 0: the vehicle drives straight in, V -> (r - delta) / v."""
    r = np.array([0.5, 1.0, 2.0, 3.0])
    errors = []
    for sigma in (0.1, 0.05, 0.02, 0.005):
        s = solve_hjb(HJBConfig(sigma=sigma, n_r=68, n_phi=64))
        exact = (r - s.config.delta) / s.config.v
        errors.append(np.max(np.abs(s.value_at(r, 0.0) / exact - 1)))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 0.01, errors


def test_values_converge_under_grid_refinement() -> None:
    points = (np.array([0.6, 1.5, 2.5, 2.5]), np.array([0.0, np.pi / 2, -np.pi / 2, np.pi]))
    values = [
        solve_hjb(HJBConfig(n_r=n_r, n_phi=n_phi)).value_at(*points)
        for n_r, n_phi in ((17, 16), (34, 32), (68, 64), (136, 128))
    ]
    diffs = [np.max(np.abs(b - a)) for a, b in zip(values, values[1:], strict=False)]
    assert diffs[1] < 0.7 * diffs[0] and diffs[2] < 0.7 * diffs[1], diffs
    assert diffs[-1] < 0.01 * np.max(np.abs(values[-1]))


def test_feedback_cost_matches_fixed_policy_value_iteration(small: HJBSolution) -> None:
    """Sparse policy evaluation vs. brute-force iteration of the fixed-policy chain."""
    c = small.config
    rng = np.random.default_rng(3)
    control = np.clip(small.control + rng.normal(0, 0.3, small.control.shape), -1, 1)
    w = evaluate_policy(c, control)
    r, phi = np.meshgrid(r_grid(c)[1:-1], phi_grid(c), indexing="ij")
    u = control[1:-1]
    tr = transitions(c, r, phi, u)
    it = np.zeros((c.n_r + 1, c.n_phi))
    it[-1] = c.boundary_penalty
    for _ in range(200_000):
        new = (
            tr.r_plus * it[2:]
            + tr.r_minus * it[:-2]
            + tr.phi_plus * np.roll(it[1:-1], -1, axis=1)
            + tr.phi_minus * np.roll(it[1:-1], 1, axis=1)
            + (1 + c.epsilon * u * u) * tr.dt
        )
        change = np.max(np.abs(new - it[1:-1]))
        it[1:-1] = new
        if change < 1e-13:
            break
    np.testing.assert_allclose(w, it, rtol=0, atol=1e-8)
    # The optimal feedback's own cost is the value; any other feedback costs at least as much.
    np.testing.assert_allclose(small.feedback_cost(), small.value, rtol=0, atol=1e-9)
    assert np.all(w >= small.value - 1e-9)


def test_hitting_time_brackets_the_value(medium: HJBSolution) -> None:
    """V = E[int (1 + eps u^2) dt] + penalty P(lost), so E[T] <= V - penalty P <= (1 + eps) E[T]."""
    c = medium.config
    t = medium.hitting_time()
    p_lost = evaluate_policy(c, medium.control, running_cost=0.0, boundary=(0.0, 1.0))
    running = medium.value - c.boundary_penalty * p_lost
    inner = slice(1, -1)
    assert np.all(t[inner] > 0) and np.all(t[0] == 0) and np.all(t[-1] == 0)
    assert np.all(t[inner] <= running[inner] + 1e-9)
    assert np.all(running[inner] <= (1 + c.epsilon) * t[inner] + 1e-9)
    assert np.all((p_lost >= -1e-12) & (p_lost <= 1 + 1e-12))
    # Far from r_max the vehicle is hardly ever lost: E[T] ~ V there.
    row = np.searchsorted(medium.r, 1.5)
    assert np.max(p_lost[row]) < 1e-6
    assert t[row, c.n_phi // 2] == pytest.approx((1.5 - c.delta) / c.v, rel=0.05)


# -- interpolation ----------------------------------------------------------------------------
def test_interpolation_hits_nodes_is_periodic_and_broadcasts(small: HJBSolution) -> None:
    c = small.config
    r, phi = np.meshgrid(small.r, small.phi, indexing="ij")
    np.testing.assert_allclose(small.value_at(r, phi), small.value, atol=1e-12)
    np.testing.assert_allclose(small.control_at(r, phi), small.control, atol=1e-12)
    np.testing.assert_allclose(small.value_at(r, phi + 2 * np.pi), small.value, atol=1e-9)
    np.testing.assert_allclose(small.value_at(r, phi - 4 * np.pi), small.value, atol=1e-9)
    assert small.value_at(np.ones((3, 1)), np.zeros(5)).shape == (3, 5)
    assert np.ndim(small.value_at(1.0, 0.0)) == 0
    assert small.value_at(0.01, 0.3) == 0.0  # inside the target ball
    assert small.value_at(10.0, 0.3) == c.boundary_penalty
    with pytest.raises(ValueError, match="finite"):
        small.value_at(np.nan, 0.0)


def test_interpolation_is_bilinear() -> None:
    c = SMALL
    r, phi = r_grid(c), phi_grid(c)
    table = 2.0 + 3.0 * r[:, None] + 0.0 * phi[None]
    table = table + np.where(np.arange(c.n_phi) % 2 == 0, 1.0, 0.0)[None]
    sol = HJBSolution.from_tables(c, table, np.zeros_like(table))
    rr = np.array([0.3, 1.234, 3.49])
    # Linear in r at a node in phi, the mean of neighbours halfway between phi nodes.
    np.testing.assert_allclose(sol.value_at(rr, phi[2]), 2 + 3 * rr + 1, rtol=1e-12)
    np.testing.assert_allclose(sol.value_at(rr, phi[3] + c.h_phi / 2), 2 + 3 * rr + 0.5)
    # Across the periodic seam: between phi = pi - h (odd, +0) and pi = -pi (even, +1).
    np.testing.assert_allclose(sol.value_at(rr, np.pi - c.h_phi / 4), 2 + 3 * rr + 0.75)
