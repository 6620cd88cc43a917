"""World-frame leg solver (auv_gym.hjb.world.solver), against independent references.

References: the chain's probabilities written out here; a plain value iteration over a
finite control set (brute force over u); the relative-coordinate HJB solution (its own
solver and grid) for zero current; Monte Carlo of the feedbacks on common noise.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from auv_gym.config import AUVConfig
from auv_gym.currents import CurrentBank, Placement
from auv_gym.hjb import HJBConfig, HJBSolution, solve_hjb
from auv_gym.hjb.world import kernels as kern
from auv_gym.hjb.world.cache import leg_cache_path, load_or_solve_leg
from auv_gym.hjb.world.chain import kernel_args, leg_grid, world_transitions
from auv_gym.hjb.world.rollout import leg_noise, paired_difference, rollout_leg
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.hjb.world.solver import reference_solve, solve_leg

CFG = HJBConfig()
START, TARGET = (0.0, 0.0), (1.0, 0.0)
SMALL: dict[str, Any] = {"margin": 0.3, "h": 0.05, "n_theta": 32}


@pytest.fixture(scope="module")
def relative() -> HJBSolution:
    return solve_hjb(CFG)


@pytest.fixture(scope="module")
def zero_leg() -> LegSolution:
    return solve_leg(CFG, START, TARGET)


@pytest.fixture(scope="module")
def bank() -> CurrentBank:
    amp = AUVConfig(current_model="gradient", current_strength=0.4).current_amplitude
    return CurrentBank("gradient", n=256, amplitude=amp, size=4, seed=0)


def _current(bank: CurrentBank, placement: Placement, sign: float = 1.0):
    def f(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cx, cy = bank.placement_velocity(placement, x, y)
        return sign * cx, sign * cy

    return f


# -- the chain --------------------------------------------------------------------------------
@pytest.mark.parametrize("constant_q", [False, True])
def test_transition_probabilities_are_nonnegative_and_sum_to_one(constant_q: bool) -> None:
    rng = np.random.default_rng(0)
    n = 20_000
    theta = rng.uniform(-np.pi, np.pi, n)
    u = rng.uniform(-1.0, 1.0, n)
    u[:100] = rng.choice([-1.0, 0.0, 1.0], 100)
    cx, cy = rng.normal(0.0, 2.0 * CFG.v, (2, n))  # far stronger than any default current
    for h, n_theta in ((0.025, 64), (0.1, 8), (0.005, 256)):
        tr = world_transitions(CFG, h, n_theta, theta, u, cx, cy, constant_q=constant_q)
        probs = np.stack([getattr(tr, f) for f in tr._fields if f != "dt"])
        assert np.all(probs >= -1e-15)
        np.testing.assert_allclose(probs.sum(axis=0), 1.0, rtol=0, atol=1e-12)
        # Local consistency: E[dx] = b_x dt exactly, E[dtheta] = u / rho_min dt.
        h_t = 2 * np.pi / n_theta
        mean_x = (tr.x_plus - tr.x_minus) * h
        np.testing.assert_allclose(mean_x, (CFG.v * np.cos(theta) + cx) * tr.dt, atol=1e-13)
        mean_t = (tr.theta_plus - tr.theta_minus) * h_t
        np.testing.assert_allclose(mean_t, u / CFG.rho_min * tr.dt, atol=1e-13)
    if constant_q:  # dt does not depend on u
        a = world_transitions(CFG, 0.025, 64, theta, -1.0, cx, cy, constant_q=True).dt
        b = world_transitions(CFG, 0.025, 64, theta, 0.3, cx, cy, constant_q=True).dt
        np.testing.assert_array_equal(a, b)


def _chain_operator(grid, value: np.ndarray, control: np.ndarray, h: float, constant_q: bool):
    """T_u V at interior nodes from world_transitions (numpy, independent of the kernels)."""
    n_theta = grid.thetas.size
    th = grid.thetas[:, None, None]
    tr = world_transitions(
        CFG, h, n_theta, th, control, grid.cx[None], grid.cy[None], constant_q=constant_q
    )
    c = (slice(None), slice(1, -1), slice(1, -1))
    out = (
        tr.x_plus[c] * value[:, 2:, 1:-1]
        + tr.x_minus[c] * value[:, :-2, 1:-1]
        + tr.y_plus[c] * value[:, 1:-1, 2:]
        + tr.y_minus[c] * value[:, 1:-1, :-2]
        + tr.theta_plus[c] * np.roll(value, -1, axis=0)[c]
        + tr.theta_minus[c] * np.roll(value, 1, axis=0)[c]
        + tr.stay[c] * value[c]
        + (1.0 + CFG.epsilon * control[c] ** 2) * tr.dt[c]
    )
    return out


@pytest.mark.parametrize("constant_q", [False, True])
def test_solution_is_the_fixed_point_of_the_chain_under_its_control(
    bank: CurrentBank, constant_q: bool
) -> None:
    cur = _current(bank, Placement(1, 0.5, 1.5, 2))
    sol = solve_leg(CFG, START, (0.6, 0.3), cur, **SMALL)
    grid = leg_grid(CFG, START, (0.6, 0.3), cur, SMALL["margin"], SMALL["h"], SMALL["n_theta"])
    free = (grid.fixed == kern.FREE)[1:-1, 1:-1]
    tv = _chain_operator(grid, sol.value, sol.control, SMALL["h"], constant_q)
    err = np.abs(tv - sol.value[:, 1:-1, 1:-1])[:, free]
    assert err.max() < 50 * sol.tol, err.max()
    # The kernels' policy operator agrees with the probabilities written out here.
    k_tv = kern.policy_operator(
        np.array(sol.value), *kernel_args(CFG, grid, SMALL["h"]), np.array(sol.control)
    )
    np.testing.assert_allclose(
        k_tv[:, 1:-1, 1:-1][:, free],
        _chain_operator(grid, sol.value, sol.control, SMALL["h"], False)[:, free],
        rtol=1e-12,
    )


def test_control_table_is_the_constant_q_minimiser(zero_leg: LegSolution) -> None:
    v = np.asarray(zero_leg.value)
    scale = 2 * CFG.epsilon * CFG.rho_min * (2 * np.pi / zero_leg.n_theta)
    vp, vm = np.roll(v, -1, axis=0), np.roll(v, 1, axis=0)
    up = np.clip(-(vp - v) / scale, 0.0, 1.0)
    um = np.clip((vm - v) / scale, -1.0, 0.0)
    a = 1.0 / (CFG.rho_min * 2 * np.pi / zero_leg.n_theta)
    bp = CFG.epsilon * up**2 + a * up * (vp - v)
    bm = CFG.epsilon * um**2 - a * um * (vm - v)
    u = np.where(bp <= bm, up, um)
    grid = leg_grid(CFG, START, TARGET, None, zero_leg.margin, zero_leg.h, zero_leg.n_theta)
    free = np.broadcast_to(grid.fixed == kern.FREE, v.shape)
    clear = free & (np.abs(bp - bm) > 1e-6)  # away from exact ties between the branches
    err = np.abs(u - zero_leg.control)[clear]
    assert np.quantile(err, 0.999) < 0.02 and err.mean() < 1e-3
    assert np.mean(np.abs(zero_leg.control[free]) == 1.0) > 0.3  # saturated on much of the box


def test_solver_matches_plain_value_iteration_over_controls(bank: CurrentBank) -> None:
    cur = _current(bank, Placement(2, 1.0, 0.2, 5))
    fast = solve_leg(CFG, START, (0.7, -0.2), cur, **SMALL, tol=1e-8)
    ref21, _, _ = reference_solve(CFG, START, (0.7, -0.2), cur, **SMALL, tol=1e-8, n_controls=21)
    ref201, _, _ = reference_solve(CFG, START, (0.7, -0.2), cur, **SMALL, tol=1e-8, n_controls=201)
    free = fast.value < CFG.boundary_penalty
    # Continuous u can only do better than a control set, and 201 controls nearly as well.
    assert np.all(fast.value <= ref21 + 1e-6) and np.all(fast.value <= ref201 + 1e-6)
    assert np.max((ref21 - fast.value)[free]) < 2e-3 * np.max(fast.value[free])
    assert np.max(ref201 - fast.value) < np.max(ref21 - fast.value) / 20
    assert fast.residual < 1e-6 and fast.levels == 2  # h = 0.1 first, then 0.05


def test_grid_places_the_target_on_a_node_with_the_ball_and_edge_fixed(
    zero_leg: LegSolution,
) -> None:
    grid = leg_grid(CFG, START, TARGET, None, 0.5, 0.025, 64)
    assert np.min(np.abs(grid.xs - 1.0)) < 1e-12 and np.min(np.abs(grid.ys)) < 1e-12
    assert grid.xs[0] <= -0.5 and grid.xs[-1] >= 1.5 and grid.ys[0] <= -0.5 and grid.ys[-1] >= 0.5
    gx, gy = np.meshgrid(grid.xs, grid.ys, indexing="ij")
    inside = np.hypot(gx - 1.0, gy) <= CFG.delta + 1e-12
    assert np.array_equal(grid.fixed == kern.TARGET, inside) and inside.sum() == 49
    assert np.all(zero_leg.value[:, inside] == 0.0)
    assert np.all(zero_leg.value[:, 0, :] == CFG.boundary_penalty)
    assert zero_leg.value_at(1.0, 0.0, 0.3) == 0.0
    assert zero_leg.value_at(-5.0, 0.0, 0.0) == CFG.boundary_penalty  # clamped to the edge


def test_queries_interpolate_trilinearly_and_periodically(zero_leg: LegSolution) -> None:
    s = zero_leg
    k, i, j = 10, 20, 15
    x, y, th = s.xs[i], s.ys[j], s.thetas[k]
    assert s.value_at(x, y, th) == pytest.approx(s.value[k, i, j], abs=1e-12)
    assert s.value_at(x, y, th + 2 * np.pi) == pytest.approx(s.value[k, i, j], abs=1e-9)
    mid = s.value_at(x + 0.5 * s.h, y, th)
    assert mid == pytest.approx(0.5 * (s.value[k, i, j] + s.value[k, i + 1, j]), abs=1e-12)
    seam = s.value_at(x, y, np.pi - 0.5 * (2 * np.pi / s.n_theta))
    assert seam == pytest.approx(0.5 * (s.value[-1, i, j] + s.value[0, i, j]), abs=1e-9)
    out = s.control_at(np.zeros((3, 4)), np.zeros((3, 4)), np.linspace(-3, 3, 4))
    assert out.shape == (3, 4) and np.all(np.abs(out) <= 1.0)
    with pytest.raises(ValueError, match="finite"):
        s.value_at(np.nan, 0.0, 0.0)


# -- Monte Carlo on common noise ----------------------------------------------------------------
STARTS = [((0.0, 0.0), (1.0, 0.0)), ((0.2, 0.3), (0.9, -0.4))]
HEADINGS = [0.0, 2.0, -2.8]


def _zero_current_gaps(relative: HJBSolution, policy_for, n: int = 600):
    rng = np.random.default_rng(42)
    gaps = []
    for start, target in STARTS:
        policy = policy_for(start, target)
        for head in HEADINGS:
            noise = leg_noise(rng, n, 40.0, 0.02)
            a = rollout_leg(policy, CFG, start, target, head, noise)
            b = rollout_leg(relative.control_at, CFG, start, target, head, noise, relative=True)
            assert a.reached.all() and b.reached.all()
            gaps.append(paired_difference(a.cost, b.cost))
    return gaps


def test_zero_current_oracle_matches_the_relative_feedback_paired(relative: HJBSolution) -> None:
    def oracle(start, target):
        return solve_leg(CFG, start, target).control_at

    for gap in _zero_current_gaps(relative, oracle):
        assert abs(gap.relative) < 0.005, gap


def test_the_paired_check_rejects_a_weaker_controller(relative: HJBSolution) -> None:
    """Power: a heading law aimed 0.3 rad off the target fails the 0.5 % check."""

    def biased(start, target):
        def u(x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
            phi = np.arctan2(target[1] - y, target[0] - x) - th
            phi = (phi + np.pi) % (2 * np.pi) - np.pi
            return np.clip(3.0 * (phi - 0.3), -1.0, 1.0)

        return u

    gaps = _zero_current_gaps(relative, biased, n=200)
    lower = [g.relative * (1.0 - 3.0 * g.standard_error / g.mean) for g in gaps]  # 3-SE bound
    assert sum(lo > 0.005 for lo in lower) >= 4, gaps


def test_value_converges_to_the_relative_value_under_refinement(relative: HJBSolution) -> None:
    heads = np.array([0.0, 1.0, 2.0, np.pi])
    errors = []
    for h, n_theta in ((0.05, 32), (0.025, 64)):
        leg = solve_leg(CFG, START, TARGET, h=h, n_theta=n_theta)
        errors.append(leg.value_at(0.0, 0.0, heads) / relative.value_at(1.0, -heads) - 1.0)
    coarse, fine = (np.max(e) for e in errors)
    # The delta-ball resolved by nodes makes V read high, by O(h): measured 2.6-3.1 % at
    # h = 0.05, 1.7-1.9 % at 0.025 (and 1.0 % at 0.0125, order 0.6-0.85).
    assert np.all(errors[0] > 0) and np.all(errors[1] > 0)
    assert fine < 0.025 and coarse / fine > 1.3


def test_gp_current_oracle_beats_the_blind_feedback_and_matches_its_value(
    bank: CurrentBank, relative: HJBSolution
) -> None:
    rng = np.random.default_rng(7)
    for f, placement in enumerate([Placement(0, 0.3, 0.5, 0), Placement(3, 2.4, 3.8, 3)]):
        cur = _current(bank, placement)
        leg = solve_leg(CFG, START, TARGET, cur)
        coarse = solve_leg(CFG, START, TARGET, cur, h=0.05, n_theta=32)
        noise = leg_noise(rng, 800, 40.0, 0.02)
        a = rollout_leg(leg.control_at, CFG, START, TARGET, 0.0, noise, current=cur)
        b = rollout_leg(
            relative.control_at, CFG, START, TARGET, 0.0, noise, current=cur, relative=True
        )
        gain = paired_difference(a.cost, b.cost)
        assert gain.mean < -3 * gain.standard_error and gain.relative < -0.01, (f, gain)
        # Its Monte Carlo cost matches its own value within the discretisation bound
        # (Richardson at the measured order ~0.6: |V_h - V_h*| <= 2.5 |V_h - V_2h|), the
        # time step's bias (dt = 0.02: 0.5 %) and 3 standard errors.
        v_h = float(leg.value_at(0.0, 0.0, 0.0))
        bound = 2.5 * abs(v_h - float(coarse.value_at(0.0, 0.0, 0.0))) + 0.005 * v_h
        se = float(np.std(a.cost, ddof=1) / math.sqrt(a.cost.size))
        assert abs(a.cost.mean() - v_h) < bound + 3 * se, (f, a.cost.mean(), v_h, bound)


def test_a_mis_signed_current_loses_to_the_blind_feedback(
    bank: CurrentBank, relative: HJBSolution
) -> None:
    """Power of the paired GP test: the oracle of the negated field is worse than blind."""
    placement = Placement(0, 0.3, 0.5, 0)
    cur = _current(bank, placement)
    wrong = solve_leg(CFG, START, TARGET, _current(bank, placement, -1.0))
    noise = leg_noise(np.random.default_rng(8), 400, 40.0, 0.02)
    a = rollout_leg(wrong.control_at, CFG, START, TARGET, 0.0, noise, current=cur)
    b = rollout_leg(relative.control_at, CFG, START, TARGET, 0.0, noise, current=cur, relative=True)
    gap = paired_difference(a.cost, b.cost)
    assert gap.mean > 3 * gap.standard_error


# -- files and cache --------------------------------------------------------------------------
def test_save_load_roundtrip_and_damaged_files(tmp_path: Path, bank: CurrentBank) -> None:
    sol = solve_leg(
        CFG,
        START,
        (0.5, 0.2),
        _current(bank, Placement(1, 0.1, 0.2, 1)),
        **SMALL,
        current_key="test:1",
    )
    path = sol.save(tmp_path / "leg.npz")
    back = LegSolution.load(path)
    assert back.config == sol.config and back.current_key == "test:1" and back.sweeps == sol.sweeps
    np.testing.assert_array_equal(back.value, sol.value)
    np.testing.assert_array_equal(back.control, sol.control)
    assert back.value_at(0.1, 0.1, 0.2) == sol.value_at(0.1, 0.1, 0.2)
    with np.load(path) as npz:
        data = {k: npz[k] for k in npz.files}
    data["value"] = data["value"] + 1e-9
    np.savez(tmp_path / "tampered.npz", **data)
    bad = tmp_path / "trunc.npz"
    bad.write_bytes(path.read_bytes()[:100])
    for p in (tmp_path / "tampered.npz", bad):
        with pytest.raises(ValueError, match=str(p.name)):
            LegSolution.load(p)
    with zipfile.ZipFile(tmp_path / "empty.npz", "w"):
        pass
    with pytest.raises(ValueError, match="empty.npz"):
        LegSolution.load(tmp_path / "empty.npz")


def test_cache_is_keyed_by_leg_current_and_resolution(tmp_path: Path, bank: CurrentBank) -> None:
    cur = _current(bank, Placement(1, 0.1, 0.2, 1))
    first = load_or_solve_leg(
        CFG, START, (0.5, 0.2), cur, current_key="k1", cache_dir=tmp_path, **SMALL
    )
    files = sorted(tmp_path.glob("leg-*.npz"))
    assert len(files) == 1
    again = load_or_solve_leg(
        CFG, START, (0.5, 0.2), cur, current_key="k1", cache_dir=tmp_path, **SMALL
    )
    assert again.wall_time == first.wall_time  # loaded, not re-solved
    keys = {
        leg_cache_path(CFG, START, (0.5, 0.2), k, cache_dir=tmp_path, **kw)
        for k, kw in (("k1", SMALL), ("k2", SMALL), ("k1", {**SMALL, "h": 0.04}), ("none", SMALL))
    }
    assert len(keys) == 4 and files[0] in keys
    files[0].write_bytes(b"junk")
    fresh = load_or_solve_leg(
        CFG, START, (0.5, 0.2), cur, current_key="k1", cache_dir=tmp_path, **SMALL
    )
    np.testing.assert_array_equal(fresh.value, first.value)
    with pytest.raises(ValueError, match="current_key"):
        load_or_solve_leg(CFG, START, (0.5, 0.2), cur, cache_dir=tmp_path, **SMALL)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"h": 0.0}, "h must be"),
        ({"h": 0.2}, "h must be"),
        ({"margin": 0.05}, "margin must be"),
        ({"n_theta": 7}, "n_theta must be"),
        ({"n_theta": 6}, "n_theta must be"),
        ({"tol": -1.0}, "tol must be"),
    ],
)
def test_bad_arguments_are_named(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        solve_leg(CFG, START, TARGET, **kwargs)


def test_bad_points_and_currents_are_named() -> None:
    with pytest.raises(ValueError, match="start"):
        solve_leg(CFG, (0.0, math.nan), TARGET)
    with pytest.raises(ValueError, match="target"):
        solve_leg(CFG, START, (1.0, 2.0, 3.0))
    with pytest.raises(TypeError, match="current"):
        solve_leg(CFG, START, TARGET, current=3.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="non-finite"):
        solve_leg(CFG, START, TARGET, lambda x, y: (np.full_like(x, np.nan), y), **SMALL)
    with pytest.raises(TypeError, match="HJBConfig"):
        solve_leg(AUVConfig(), START, TARGET)  # type: ignore[arg-type]
