"""Oracle-shaped training (baselines/training/oracle_shaping.py): the potential against
closed forms and the leg tables, the shaping's telescoping sum, the pool, the YAML key."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("numba")

from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from auv_gym.benchmark.tiers import tier_config  # noqa: E402
from auv_gym.envs.vector import AUVWaypointVectorEnv  # noqa: E402
from baselines.imitation.dagger import DaggerConfig  # noqa: E402
from baselines.training.hyperparams import load_hyperparams  # noqa: E402
from baselines.training.oracle_shaping import (  # noqa: E402
    SOURCE_CONFIG,
    MissionPool,
    MissionPoolVecEnv,
    OracleShaping,
    check_pool_spec,
)
from baselines.training.pool import training_config  # noqa: E402

#: A calm 3-leg mission: windows of 2 legs are legs (1, 2) and (2, 3).
MISSION = np.array([[0.0, 0.0], [0.8, 0.0], [0.8, 0.6], [0.2, 0.6]])
GAMMA = 0.99


@pytest.fixture(scope="module")
def calm() -> tuple:
    cfg = tier_config("calm", obs_mode="extended", dt=0.05)
    return cfg, MissionPool("calm", (MISSION,), (None,), 2).solved(cfg, 0.05)


def phi_ref(pool: MissionPool, window: np.ndarray, ws: object, idx: np.ndarray) -> np.ndarray:
    """The potential of ``ws``'s states ``idx`` from each leg's own ``value_at`` (the
    solution's trilinear; not the pool's flat tables) and heading means of the legs to come."""
    out = []
    for i in idx:
        s, a = pool.sources[int(window[i])]
        legs = pool.solutions[s][a : a + pool.legs]  # type: ignore[index]
        k = int(ws.target[i])  # type: ignore[attr-defined]
        v = float(legs[k - 1].value_at(ws.x[i], ws.y[i], ws.heading[i]))  # type: ignore[attr-defined]
        rest = sum(float(np.mean(lg.value_at(*lg.start, lg.thetas))) for lg in legs[k:])
        out.append(-(v + rest))
    return np.array(out)


def test_on_a_calm_leg_the_potential_is_minus_the_time_to_go(calm) -> None:
    """Calm field, last leg (no legs to come): pointing at the target, the cost-to-go is the
    straight run (r - delta) / v; pointing away it is the Dubins turn (pi rho_min time,
    eps pi rho_min control, a detour of 2 v rho_min) plus the run. A potential in other
    units (distance, not time), of the other sign, or with the next leg's cost added fails."""
    cfg, pool = calm
    w = 1  # legs 2, 3 of MISSION; at target index 2, leg 3 (0.8, 0.6) -> (0.2, 0.6) is last
    for r in (0.3, 0.5, 0.7):
        x, y = 0.2 + r, 0.6
        straight = (r - cfg.delta) / cfg.v
        turn = (
            math.pi * cfg.rho_min * (1 + cfg.epsilon)
            + (r + 2 * cfg.v * cfg.rho_min - cfg.delta) / cfg.v
        )
        got = pool.potential([w, w], [x, x], [y, y], [math.pi, 0.0], [2, 2])
        assert got[0] == pytest.approx(-straight, rel=0.12)
        assert got[1] == pytest.approx(-turn, rel=0.12)
        assert got[1] < got[0] - 0.8 * math.pi * cfg.rho_min


def test_the_potential_is_the_legs_value_plus_the_legs_to_come(calm) -> None:
    """At random states of every window and leg inside its box (shrunk by the ``inset``
    of 2 steps), against each leg's ``value_at``."""
    _, pool = calm
    rng = np.random.default_rng(0)
    n = 64
    window = rng.integers(0, len(pool.windows), n)
    k = rng.integers(1, 3, n)
    x, y = np.zeros(n), np.zeros(n)
    for i in range(n):
        s, a = pool.sources[window[i]]
        lg = pool.solutions[s][a + k[i] - 1]  # type: ignore[index]
        x[i] = rng.uniform(lg.xs[0] + 2 * lg.h, lg.xs[-1] - 2 * lg.h)
        y[i] = rng.uniform(lg.ys[0] + 2 * lg.h, lg.ys[-1] - 2 * lg.h)
    th = rng.uniform(-math.pi, math.pi, n)

    class WS:
        pass

    ws = WS()
    ws.x, ws.y, ws.heading, ws.target = x, y, th, k  # type: ignore[attr-defined]
    want = phi_ref(pool, window, ws, np.arange(n))
    np.testing.assert_allclose(pool.potential(window, x, y, th, k), want, rtol=1e-9, atol=1e-9)
    # the legs to come count: leg 1 of window 0 carries leg 2's heading mean (> 3 units)
    assert pool.tables is not None and pool.tables.rest[0, 0] > 3.0
    assert pool.tables.rest[0, 1] == 0.0 and pool.tables.rest[1, 1] == 0.0


def test_outside_the_box_the_potential_adds_the_distance_at_speed(calm) -> None:
    """Beyond the box (shrunk by ``inset`` steps) the value is read at the clamped point
    plus the distance over v: continuous at the shrunk edge, growing at speed v."""
    cfg, pool = calm
    lg = pool.solutions[0][1]  # type: ignore[index]
    edge = float(lg.xs[-1] - 2 * lg.h)
    y, th = 0.3, 0.4
    inner = -float(lg.value_at(edge, y, th)) - float(pool.tables.rest[1, 0])  # type: ignore[union-attr]
    for d in (0.0, 0.2, 1.0):
        got = pool.potential([1], [edge + d], [y], [th], [1])[0]
        assert got == pytest.approx(inner - d / cfg.v, abs=1e-9)
    far = pool.potential([1], [edge + 1e3], [y], [th], [1])[0]
    assert far == pytest.approx(-cfg.boundary_penalty - pool.tables.rest[1, 0])  # type: ignore[union-attr]


def _episode_sums(calm, max_time: float | None, wrapper_gamma: float) -> tuple:
    """One episode per sub-env through the shaped pool env, stepped beside the plain vector
    env on the same missions, seeds and actions: the discounted sum of the shaping terms
    (shaped minus plain reward), its closed form ``gamma^T Phi(s_T) [bootstrapped] -
    Phi(s_0)`` from :func:`phi_ref`, and which episodes SB3 bootstraps."""
    cfg, pool = calm
    cfg = cfg.replace(max_time=max_time)
    n = 6
    env = MissionPoolVecEnv.make_pool(n, pool, seed=3, config=cfg)
    shaped = OracleShaping(VecMonitor(env), wrapper_gamma)
    shaped.seed(7)
    obs = shaped.reset()
    ref = AUVWaypointVectorEnv(num_envs=n, config=cfg)
    window = env.window.copy()
    ref_obs, _ = ref.reset(seed=7, options={"missions": [pool.windows[w] for w in window]})
    np.testing.assert_array_equal(obs, ref_obs)
    phi0 = phi_ref(pool, window, ref.world_state(), np.arange(n))
    acc, disc, phi_end = np.zeros(n), np.ones(n), np.zeros(n)
    done, boot = np.zeros(n, bool), np.zeros(n, bool)
    while not done.all():
        act = np.clip(3.0 * ref_obs[:, 1:2], -1.0, 1.0).astype(np.float32)
        _, r_shaped, d, infos = shaped.step(act)
        ref_obs, r, term, trunc, _ = ref.step(act)
        live = ~done
        np.testing.assert_array_equal(d[live], (term | trunc)[live])
        acc[live] += disc[live] * (r_shaped[live] - r[live])
        disc[live] *= GAMMA
        for i in np.flatnonzero(d & live):
            boot[i] = infos[i]["TimeLimit.truncated"]
            phi_end[i] = phi_ref(pool, window, ref.world_state(), np.array([i]))[0]
        done |= d
    return acc, np.where(boot, disc * phi_end, 0.0) - phi0, boot


@pytest.mark.parametrize("max_time", [None, 2.5])
def test_the_shaping_terms_telescope_to_the_closed_form(calm, max_time) -> None:
    """Reached episodes (``Phi(s_T) = 0``: the sum is ``-Phi(s_0)``) and time-limit
    truncations (bootstrapped by SB3: ``gamma^T Phi(s_T) - Phi(s_0)``)."""
    acc, want, boot = _episode_sums(calm, max_time, GAMMA)
    assert boot.all() if max_time else not boot.any()
    np.testing.assert_allclose(acc, want, rtol=0, atol=2e-3)
    assert np.abs(want).min() > 1.0  # the sums are not trivially small


@pytest.mark.parametrize("max_time", [None, 2.5])
def test_the_telescoping_check_has_power_against_a_missing_discount(calm, max_time) -> None:
    """A wrapper shaping with gamma = 1 (``Phi(s') - Phi(s)``) under a discount of 0.99
    misses the closed form by far more than the tolerance above."""
    acc, want, _ = _episode_sums(calm, max_time, 1.0)
    assert np.abs(acc - want).max() > 0.1


def test_the_pool_is_the_imitation_pools_legs_in_windows() -> None:
    """20 missions of 4 legs -> 60 windows of 2 consecutive legs, each with its mission's
    placement; the draws per training seed are reproducible and differ between seeds."""
    for tier in ("calm", "currents", "strong"):
        assert training_config(tier, **SOURCE_CONFIG) == DaggerConfig().env_config(tier)
    pool = MissionPool.draw("strong", 20, 2)
    assert len(pool.windows) == 60 and len(set(pool.placements)) == 20
    for w, (s, a) in zip(pool.windows, pool.sources, strict=True):
        np.testing.assert_array_equal(w, pool.missions[s][a : a + 3])
    kw = dict(obs_mode="patch", current_model="gradient", current_strength=0.8, dt=0.05)
    draws = []
    for seed in (0, 0, 1):
        env = MissionPoolVecEnv.make_pool(8, pool, seed, **kw)
        env.seed(seed)
        env.reset()
        first = env.window.copy()
        placements = env.native.current_placements
        assert [tuple(p[i] for p in placements) for i in range(8)][0][0] == \
            pool.window_placement(int(first[0]))[0]  # fmt: skip
        draws.append(first)
        env.close()
    np.testing.assert_array_equal(draws[0], draws[1])
    assert not np.array_equal(draws[0], draws[2])


def test_the_pool_key_is_checked(tmp_path) -> None:
    """The shipped comparison's entries load; a bad ``pool`` is one ValueError naming it."""
    for preset in ("patch_strong_pool", "patch_strong_shaped", "patch_pool", "patch_shaped"):
        hp = load_hyperparams(preset, "results/shaped/ppo_shaped.yml")
        assert hp.pool is not None and hp.oracle_shaped == preset.endswith("_shaped")
    strong = {"current_model": "gradient", "current_strength": 0.8}
    assert check_pool_spec({"tier": "d"}, strong)["tier"] == "strong"
    with pytest.raises(ValueError, match="current_strength"):
        check_pool_spec({"tier": "strong"}, {**strong, "current_strength": 0.4})
    with pytest.raises(ValueError, match="pool must be a mapping"):
        check_pool_spec({"tier": "strong", "size": 3}, strong)
    with pytest.raises(ValueError, match="pool.legs"):
        check_pool_spec({"tier": "strong", "legs": 5}, strong)
    with pytest.raises(ValueError, match="pool.shaping"):
        check_pool_spec({"tier": "strong", "shaping": 1}, strong)
    path = tmp_path / "h.yml"
    path.write_text("x:\n  env_id: AUVInformative-v0\n  pool: {tier: strong}\n")
    with pytest.raises(ValueError, match="AUVWaypoint-v0 only"):
        load_hyperparams("x", path)
