"""The world-frame leg solver where the noise dominates (sigma = 0.25): its domain is the
env's own ``r_max`` disc, it hands over to the relative-coordinate feedback near the
target, and its defaults follow sigma. References: the env's edge and the relative HJB
solution (its own solver and grid), Monte Carlo on common noise.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from auv_gym.config import AUVConfig
from auv_gym.currents import CurrentBank, Placement
from auv_gym.dynamics import relative_coordinates, wrap_angle
from auv_gym.hjb import HJBConfig, HJBSolution, solve_hjb
from auv_gym.hjb.world import kernels as kern
from auv_gym.hjb.world.chain import handover_values, leg_grid
from auv_gym.hjb.world.rollout import leg_noise, paired_difference, rollout_leg
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.hjb.world.solver import (
    default_h,
    default_handover,
    default_margin,
    leg_feedback,
    solve_leg,
)
from auv_gym.npz_archive import npz_checksum
from baselines.classical import compensating_heading

PAPER = HJBConfig()
NOISY = HJBConfig(sigma=0.25)
START, TARGET = (0.0, 0.0), (1.4, 0.0)


@pytest.fixture(scope="module")
def noisy_relative() -> HJBSolution:
    return solve_hjb(NOISY)


@pytest.fixture(scope="module")
def noisy_leg(noisy_relative: HJBSolution) -> LegSolution:
    """The defaults at sigma = 0.25, without current (the whole disc, h = 0.05)."""
    return solve_leg(NOISY, START, TARGET, blind=noisy_relative)


def test_defaults_follow_sigma() -> None:
    assert default_margin(PAPER) == 0.5 and default_margin(NOISY) == pytest.approx(2.5)
    assert default_h(PAPER) == 0.025 and default_h(NOISY) == 0.05
    assert default_handover(PAPER) == PAPER.delta
    assert default_handover(NOISY) == pytest.approx(0.25**2 / 0.15)


def test_the_box_is_clipped_to_the_r_max_disc_whose_outside_is_the_edge() -> None:
    h = 0.1
    grid = leg_grid(PAPER, START, TARGET, None, 10.0, h, 8)
    t = np.array(TARGET)
    for axis, nodes in enumerate((grid.xs, grid.ys)):
        assert nodes[0] >= t[axis] - PAPER.r_max - h - 1e-9
        assert nodes[-1] <= t[axis] + PAPER.r_max + h + 1e-9
        assert nodes[0] < t[axis] - PAPER.r_max + h and nodes[-1] > t[axis] + PAPER.r_max - h
    gx, gy = np.meshgrid(grid.xs, grid.ys, indexing="ij")
    dist = np.hypot(gx - t[0], gy - t[1])
    assert np.all(grid.fixed[dist >= PAPER.r_max] == kern.EDGE)
    inner = (dist < PAPER.r_max - 1e-9) & (dist > PAPER.delta * (1.0 + 1e-9))
    inner[[0, -1], :] = inner[:, [0, -1]] = False
    assert np.all(grid.fixed[inner] == kern.FREE)
    # margin 0.5 keeps the leg's own box, well inside the disc (the paper's setting)
    small = leg_grid(PAPER, START, TARGET, None, 0.5, h, 8)
    assert small.xs[0] == pytest.approx(-0.5) and small.ys[-1] == pytest.approx(0.5)


def test_handover_values_are_the_relative_value_at_each_nodes_r_and_phi(
    noisy_relative: HJBSolution,
) -> None:
    grid = leg_grid(NOISY, START, TARGET, None, 2.0, 0.05, 16, handover=0.4)
    vals = handover_values(noisy_relative, grid, np.array(TARGET))
    ii, jj = np.nonzero(grid.fixed == kern.TARGET)
    assert ii.size > 150  # a disc of radius 8 h
    for k in (0, 5, 11):
        r, phi = relative_coordinates(
            grid.xs[ii], grid.ys[jj], np.full(ii.size, grid.thetas[k]), *TARGET
        )
        want = np.where(r <= NOISY.delta, 0.0, noisy_relative.value_at(r, phi))
        np.testing.assert_allclose(vals[k, ii, jj], want, rtol=1e-12, atol=1e-12)
    assert np.all(vals[:, grid.fixed != kern.TARGET] == 0.0)


def test_the_solution_holds_the_handover_values_and_the_feedback_hands_over(
    noisy_leg: LegSolution, noisy_relative: HJBSolution
) -> None:
    leg = noisy_leg
    assert leg.hands_over and leg.margin == pytest.approx(2.5) and leg.h == 0.05
    assert leg.residual < 1e-5
    # a node 0.3 from the target, inside the handover ball, keeps V(r, phi)
    i = int(np.argmin(np.abs(leg.xs - (TARGET[0] - 0.3))))
    j = int(np.argmin(np.abs(leg.ys)))
    for k in (0, 20, 40):
        r, phi = relative_coordinates(leg.xs[i], leg.ys[j], leg.thetas[k], *TARGET)
        assert leg.value[k, i, j] == pytest.approx(float(noisy_relative.value_at(r, phi)))
    feedback = leg_feedback(leg, noisy_relative)
    rng = np.random.default_rng(3)
    x = TARGET[0] + rng.uniform(-1.0, 1.0, 500)
    y = rng.uniform(-1.0, 1.0, 500)
    th = rng.uniform(-math.pi, math.pi, 500)
    r, phi = relative_coordinates(x, y, th, *TARGET)
    u = feedback(x, y, th)
    inside = r <= leg.handover
    assert 30 < inside.sum() < 470
    np.testing.assert_allclose(u[inside], noisy_relative.control_at(r[inside], phi[inside]))
    np.testing.assert_allclose(u[~inside], leg.control_at(x[~inside], y[~inside], th[~inside]))


def test_at_sigma_025_the_zero_current_oracle_matches_the_relative_feedback(
    noisy_leg: LegSolution, noisy_relative: HJBSolution
) -> None:
    """Paired on common noise, 400 episodes from two headings: within 1 % (measured:
    0.2-0.3 %). Power: the previous defaults (margin 0.5, no handover: a box whose
    absorbing edge the noise reaches) lose by more than 20 %."""
    rng = np.random.default_rng(7)
    feedback = leg_feedback(noisy_leg, noisy_relative)
    narrow = solve_leg(NOISY, START, TARGET, margin=0.5, handover=NOISY.delta)
    for heading in (0.0, 2.5):
        noise = leg_noise(rng, 400, 200.0, 0.02)
        a = rollout_leg(feedback, NOISY, START, TARGET, heading, noise)
        b = rollout_leg(noisy_relative.control_at, NOISY, START, TARGET, heading, noise,
                        relative=True)  # fmt: skip
        for out in (a, b):  # every episode ends (reached, or lost at r_max: rare)
            assert np.all(out.reached | out.lost) and out.lost.mean() < 0.02
        gap = paired_difference(a.cost, b.cost)
        assert abs(gap.relative) < 0.01 and abs(gap.mean) < 3 * gap.standard_error + 0.02, gap
        c = rollout_leg(narrow.control_at, NOISY, START, TARGET, heading, noise)
        weak = paired_difference(c.cost, b.cost)
        assert weak.relative > 0.2 and weak.mean > 5 * weak.standard_error, weak


def test_handover_roundtrips_and_version_1_files_still_read(
    tmp_path: Path, noisy_leg: LegSolution
) -> None:
    path = noisy_leg.save(tmp_path / "leg.npz")
    back = LegSolution.load(path)
    assert back.handover == pytest.approx(noisy_leg.handover) and back.hands_over
    # a version-1 file (no handover: the target ball) reads with handover = delta
    small = solve_leg(PAPER, START, (0.5, 0.0), margin=0.3, h=0.05, n_theta=16)
    data = small._payload()
    meta = json.loads(str(data["meta_json"]))
    meta["format_version"] = 1
    del meta["handover"]
    data["meta_json"] = np.array(json.dumps(meta, sort_keys=True))
    names = ("config_json", "meta_json", "xs", "ys", "thetas", "value", "control", "history")
    data["checksum"] = np.array(npz_checksum(data, names))  # version 1's checksum
    old = tmp_path / "v1.npz"
    np.savez(old, **data)
    loaded = LegSolution.load(old)
    assert loaded.handover is None and not loaded.hands_over
    np.testing.assert_array_equal(loaded.value, small.value)


def test_at_sigma_025_in_a_gp_current_the_oracle_ties_the_blind_law_and_beats_the_rest(
    noisy_relative: HJBSolution,
) -> None:
    """RMS current 0.4 v, sigma = 0.25, 400 episodes from two headings on common noise.
    Here the noise, not the current, decides the cost: the oracle is within 1 % of the
    blind relative feedback (measured at h = 0.05 and at h = 0.025: within 0.2-0.7 %
    either way, so the optimum's gain over the blind law is below the discretisation
    error), while the current-compensating law, which fights a current that matters
    little, loses by more than 3 paired standard errors to the oracle."""
    amp = AUVConfig(current_model="gradient", current_strength=0.4).current_amplitude
    bank = CurrentBank("gradient", n=256, amplitude=amp, size=4, seed=0)
    placement = Placement(0, 0.3, 0.5, 0)

    def cur(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return bank.placement_velocity(placement, x, y)

    def compensating(x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        cx, cy = cur(x, y)
        des = compensating_heading(TARGET[0] - x, TARGET[1] - y, cx, cy, NOISY.v)
        return np.clip(3.0 * wrap_angle(des - th), -1.0, 1.0)

    leg = solve_leg(NOISY, START, TARGET, cur, blind=noisy_relative)
    feedback = leg_feedback(leg, noisy_relative)
    rng = np.random.default_rng(11)
    for heading in (0.0, 2.5):
        noise = leg_noise(rng, 400, 200.0, 0.02)
        a = rollout_leg(feedback, NOISY, START, TARGET, heading, noise, current=cur)
        b = rollout_leg(noisy_relative.control_at, NOISY, START, TARGET, heading, noise,
                        current=cur, relative=True)  # fmt: skip
        c = rollout_leg(compensating, NOISY, START, TARGET, heading, noise, current=cur)
        tie = paired_difference(a.cost, b.cost)
        assert abs(tie.relative) < 0.01, tie
        beat = paired_difference(a.cost, c.cost)
        assert beat.mean < -3.0 * beat.standard_error, beat


def test_the_oracle_agent_acts_with_the_legs_handed_over_feedback() -> None:
    """At sigma = 0.25, in a GP current, every action of :class:`HJBOracleAgent` equals
    :func:`leg_feedback` of its solved leg at the env's world state, and the episode spends
    steps both inside and outside the handover ball (so both branches are compared)."""
    import gymnasium as gym

    import auv_gym  # noqa: F401  (registers the env)
    from auv_gym.hjb import load_or_solve
    from baselines.oracle import HJBOracleAgent

    env = gym.make("AUVWaypoint-v0", mission=np.array([[0.0, 0.0], [0.8, 0.0]]), sigma=0.25,
                   current_model="gradient", current_grid_size=256)  # fmt: skip
    agent = HJBOracleAgent(h=0.1, n_theta=16, margin=1.0, handover=0.3, cache=False).bind(env)
    obs, _ = env.reset(seed=5)
    leg = agent.leg(0)
    feedback = leg_feedback(leg, load_or_solve(leg.config))
    inside = outside = 0
    for _ in range(2000):
        w = env.unwrapped.world_state()
        x, y, th = (np.atleast_1d(a) for a in (w.x, w.y, w.heading))
        action, _ = agent.predict(obs)
        assert float(action[0]) == pytest.approx(float(np.clip(feedback(x, y, th)[0], -1, 1)))
        near = np.hypot(0.8 - x[0], y[0]) <= 0.3
        inside, outside = inside + near, outside + (not near)
        obs, _, term, trunc, _ = env.step(action)
        if term or trunc:
            break
    assert inside > 5 and outside > 5 and agent.fallback_steps == 0, (inside, outside)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"handover": 0.05}, "handover must be in"),
        ({"handover": 2.0}, "handover must be in"),
        ({"handover": math.nan}, "handover must be None or a finite number"),
        ({"handover": 0.45, "margin": 0.5}, "margin must be >= handover"),
    ],
)
def test_bad_handover_is_named(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        solve_leg(NOISY, START, TARGET, h=0.05, n_theta=16, **kwargs)


@pytest.mark.parametrize("handover", [2.0, 3.5, True])
def test_a_leg_file_with_a_handover_a_solve_cannot_make_is_refused(
    handover: object, tmp_path: Path
) -> None:
    """The same range as a solve's argument, [delta, r_max / 2], for a loaded table (it
    was [delta, r_max] before, so a damaged field in (r_max / 2, r_max] loaded)."""
    import dataclasses

    sol = solve_leg(PAPER, START, (0.5, 0.0), h=0.05, n_theta=16, margin=0.5)
    with pytest.raises(ValueError, match="handover must be"):
        dataclasses.replace(sol, handover=handover)
    ok = dataclasses.replace(sol, handover=0.5 * PAPER.r_max)  # the top of the range
    assert ok.handover == 0.5 * PAPER.r_max
