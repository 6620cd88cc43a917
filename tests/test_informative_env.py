"""AUVInformative-v0 (docs/MODEL.md §6): the information rule against a brute-force
recomputation, the failure rule, spaces, determinism and single = vector."""

from __future__ import annotations

import itertools
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import auv_gym  # noqa: F401  (registers the ids)
from auv_gym.envs.informative import AUVInformativeEnv
from auv_gym.envs.informative_bound import max_chain, square_maxima
from auv_gym.envs.informative_config import BUDGET_TIERS, InformativeConfig
from auv_gym.envs.informative_fields import make_bank
from auv_gym.envs.informative_obs import block_means
from auv_gym.envs.informative_vector import AUVInformativeVectorEnv


def brute_force(field, positions, d_r):
    """Sites and information of eq. 1-2 over the recorded positions, from scratch."""
    sites, total = [], 0.0
    for p in positions:
        if all(math.dist(p, q) > d_r for q in sites):
            sites.append(p)
            total += float(field(np.array(p)))
    return sites, total


def run(env, policy, seed, heading=None):
    obs, info = env.reset(seed=seed, options=None if heading is None else {"heading": heading})
    positions, infos, rewards = [info["position"]], [info], []
    done = False
    while not done:
        obs, r, term, trunc, info = env.step(policy(obs))
        positions.append(info["position"])
        infos.append(info)
        rewards.append(r)
        done = term or trunc
    return positions, infos, np.array(rewards)


def circling(obs):
    """A circle of radius v rho_min / u = 0.3: one lap is about 13 time units."""
    return np.array([0.075], dtype=np.float32)


def homing(obs):
    return np.array([np.clip(3.0 * obs[1], -1, 1)], dtype=np.float32)


@pytest.fixture(scope="module")
def small_env():
    return AUVInformativeEnv(field="random", start=(2.5, 3.0), end=(3.5, 3.4), time_budget=30.0)


def test_information_equals_brute_force_and_never_double_counts(small_env):
    env = small_env
    for seed, policy in ((0, circling), (1, homing), (2, circling)):
        positions, infos, _ = run(env, policy, seed)
        sites, total = brute_force(env.field, positions, env.config.d_r)
        assert infos[-1]["measurements"] == len(sites)
        assert np.allclose(env.sites, np.array(sites), rtol=0, atol=0)
        assert infos[-1]["information"] == pytest.approx(total, rel=1e-12, abs=1e-15)
    # power: the second lap of the circle revisits the first's sites; a rule that only
    # compares with the last site would count far more measurements
    positions, infos, _ = run(env, circling, 0)
    last_only = [positions[0]]
    for p in positions[1:]:
        if math.dist(p, last_only[-1]) > env.config.d_r:
            last_only.append(p)
    assert infos[-1]["reason"] == "budget"
    assert len(last_only) > infos[-1]["measurements"] + 3


def test_monotone_and_one_site_per_step(small_env):
    positions, infos, rewards = run(small_env, homing, 3)
    info_seq = np.array([i["information"] for i in infos])
    count = np.array([i["measurements"] for i in infos])
    assert np.all(np.diff(info_seq) >= 0) and np.all(np.isin(np.diff(count), (0, 1)))
    assert np.all(rewards[:-1] >= 0)


@pytest.mark.parametrize(
    ("kwargs", "heading", "policy", "reason"),
    [
        ({"start": (-122.4, 36.8), "harbour_radius": 0.0}, 0.0, lambda o: np.zeros(1), "land"),
        (
            {"field": "random", "time_budget": 200.0, "random_land": 0.0},
            None,
            lambda o: np.zeros(1),
            "out_of_bounds",
        ),
        ({"field": "random", "time_budget": 3.0, "random_land": 0.0}, None, circling, "budget"),
    ],
)
def test_failure_takes_back_everything(kwargs, heading, policy, reason):
    env = AUVInformativeEnv(**kwargs)
    _, infos, rewards = run(env, policy, 4, heading)
    assert infos[-1]["reason"] == reason
    assert infos[-1]["information"] > 0 and infos[-1]["delivered"] == 0.0
    assert rewards.sum() == pytest.approx(0.0, abs=1e-12)
    assert rewards[-1] < 0


def test_reaching_the_end_delivers_the_information():
    start, end = np.array([1.0, 1.0]), np.array([2.2, 1.6])
    kw = {"field": "random", "start": start, "end": end, "random_land": 0.0}
    env = AUVInformativeEnv(**kw, time_budget=40.0)
    positions, infos, rewards = run(env, homing, 5)
    assert infos[-1]["reason"] == "reached"
    assert math.dist(positions[-1], end) <= env.config.physics.delta
    assert rewards.sum() == pytest.approx(infos[-1]["information"], rel=1e-12)
    assert infos[-1]["delivered"] == infos[-1]["information"]
    lam = AUVInformativeEnv(**kw, energy_weight=0.5)
    _, infos2, rewards2 = run(lam, homing, 5)
    assert infos2[-1]["reason"] == "reached"
    eps, dt = lam.config.physics.epsilon, lam.config.physics.dt
    energy = 0.5 * dt * len(rewards2) * 1.0  # the (1 + eps u^2) term, u recomputed below
    assert rewards2.sum() < infos2[-1]["information"] - energy + 1e-9
    assert rewards2.sum() >= infos2[-1]["information"] - energy * (1 + eps) - 1e-9


@pytest.mark.parametrize("obs_type", ["flat", "dict"])
def test_check_env_without_warnings(obs_type):
    env = AUVInformativeEnv(field="random", obs_type=obs_type, time_budget=5.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


def test_registered_tiers_and_unwrapped_attributes():
    for env_id, budget in BUDGET_TIERS:
        env = gym.make(env_id)
        assert env.unwrapped.config.time_budget == budget
        assert env.unwrapped.config.d_r == 0.3
        assert env.unwrapped.field.name == "california-synthetic"
        env.close()


def test_determinism_and_single_equals_vector():
    n, seed = 3, 11
    vec = AUVInformativeVectorEnv(n, field="random", obs_type="dict", time_budget=6.0)
    singles = [
        AUVInformativeEnv(field="random", obs_type="dict", time_budget=6.0) for _ in range(n)
    ]
    vo, _ = vec.reset(seed=seed)
    so = [s.reset(seed=seed + i)[0] for i, s in enumerate(singles)]
    rng = np.random.default_rng(0)
    done = np.zeros(n, dtype=bool)
    ends = 0
    for _ in range(400):
        a = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        for i in range(n):
            for key in vo:
                assert np.array_equal(vo[key][i], so[i][key])
        vo, vr, vt, _, vi = vec.step(a)
        for i, s in enumerate(singles):
            if done[i]:  # the vector env autoresets (NEXT_STEP); the single env resets
                so[i], _ = s.reset()
                continue
            so[i], r, t, _, info = s.step(a[i])
            assert r == vr[i] and t == vt[i] and info["information"] == vi["information"][i]
        done = vt.copy()
        ends += int(vt.sum())
    assert ends >= n
    again = AUVInformativeVectorEnv(n, field="random", obs_type="dict", time_budget=6.0)
    a0, _ = again.reset(seed=seed)
    assert np.array_equal(a0["map"], vec.reset(seed=seed)[0]["map"])


def test_bank_lookup_is_the_fields_own():
    bank = make_bank("random", InformativeConfig(random_fields=4))
    rng = np.random.default_rng(1)
    idx = rng.integers(0, 4, 500)
    pts = rng.uniform(-0.2, 6.2, (500, 2))
    want = np.array([bank.fields[i](p) for i, p in zip(idx, pts, strict=True)])
    assert np.array_equal(bank.value(idx, pts[:, 0], pts[:, 1]), want)


def test_land_inside_is_the_land_rule_in_the_box():
    bank = make_bank("default", InformativeConfig())
    x0, x1, y0, y1 = bank.bounds
    rng = np.random.default_rng(4)
    pts = rng.uniform((x0, y0), (x1, y1), (20000, 2))
    idx = np.zeros(len(pts), dtype=np.intp)
    want = bank.land(idx, pts[:, 0], pts[:, 1])
    assert want.any() and not want.all()  # the coast is in the sample
    assert np.array_equal(bank.land_inside(idx, pts[:, 0], pts[:, 1]), want)


@pytest.mark.parametrize("g", [1, 2, 16])
@pytest.mark.parametrize("b", [1, 3, 7, 9])
def test_block_means_are_numpys_block_means(g, b):
    rng = np.random.default_rng(10 * g + b)
    for scale in (1.0, 3.7, 1e-3):
        raster = (rng.random((5, g * b, g * b)) * scale).astype(np.float32)
        raster[raster < 0.3 * scale] = 0.0
        raster[rng.random(raster.shape) < 0.05] = -1.0
        want = raster.reshape(5, g, b, g, b).mean(axis=(2, 4))
        got = block_means(raster, g, b)
        assert got.dtype == np.float32 and np.array_equal(got, want)


def test_config_errors_name_the_field():
    for kw, name in (({"time_budget": 0.0}, "time_budget"), ({"d_r": -1.0}, "d_r"),
                     ({"patch_size": 4}, "patch_size"), ({"obs_type": "img"}, "obs_type"),
                     ({"bogus": 1}, "bogus")):  # fmt: skip
        with pytest.raises(ValueError, match=name):
            AUVInformativeEnv(**kw)


# -- the upper bound ----------------------------------------------------------------------
def brute_chain(sums, v_max, dt, scale, d_r):
    """The longest chain 0 = k_1 < ... < k_K, every link qualifying, by enumeration."""
    m = len(sums) - 1

    def ok(a, b):
        return v_max * (b - a) * dt + scale * math.dist(sums[a], sums[b]) > d_r

    best = 0
    for size in range(1, m + 1):
        for ks in itertools.combinations(range(1, m + 1), size):
            chain = (0, *ks)
            if all(ok(a, b) for a, b in itertools.pairwise(chain)):
                best = max(best, size)
    return best


def test_max_chain_equals_enumeration():
    rng = np.random.default_rng(2)
    for _ in range(20):
        sums = np.concatenate([np.zeros((1, 2)), np.cumsum(rng.standard_normal((10, 2)), 0)])
        args = (1.0, 0.1, 0.15, 0.35)
        assert max_chain(sums, *args) == brute_chain(sums, *args)


def test_square_maxima_bound_the_field():
    field = make_bank("default", InformativeConfig()).fields[0]
    centres, top = square_maxima(field, 0.3)
    a = 0.3 / math.sqrt(2)
    x0, x1, y0, y1 = field.bounds
    nx, ny = math.ceil((x1 - x0) / a), math.ceil((y1 - y0) / a)
    assert len(centres) == nx * ny
    rng = np.random.default_rng(3)
    pts = rng.uniform((x0, y0), (x1, y1), (20000, 2))
    i = np.minimum(((pts[:, 0] - x0) / a).astype(int), nx - 1)
    j = np.minimum(((pts[:, 1] - y0) / a).astype(int), ny - 1)
    assert np.all(field(pts) <= top[j * nx + i])
    assert np.all(np.abs(centres[j * nx + i] - pts) <= a / 2 + 1e-12)
    assert top.max() == pytest.approx(field.values.max(), rel=1e-9)


def test_bound_is_above_the_information(small_env):
    for seed, policy in ((0, homing), (6, circling)):
        run(small_env, policy, seed)
        info_total = small_env.core.total[0]
        bound = small_env.upper_bound()
        assert info_total <= bound
