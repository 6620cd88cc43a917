"""The ``"patch"`` observation (egocentric grid of local currents) and the single env's
``current_placement`` reset option."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.config import AUVConfig
from auv_gym.envs import common
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.envs.waypoint import AUVWaypointEnv

ENV_ID = "AUVWaypoint-v0"
GP = {"current_model": "gradient", "current_grid_size": 64}
PATCH = {"obs_mode": "patch", **GP}


def steer(obs: np.ndarray) -> np.ndarray:
    """A state-dependent feedback that also reads the patch (so patch errors propagate)."""
    return np.clip(3.0 * obs[..., 1:2] + 0.5 * obs[..., -1:], -1.0, 1.0).astype(np.float32)


def patch_by_hand(env: AUVWaypointEnv) -> np.ndarray:
    """The patch from the env's world state and current_function, point by point in plain
    Python: grid point (i, j) at p + a_i e_forward + b_j e_left, current rotated by -theta."""
    cfg = env.episode_config
    k, s, v = cfg.patch_size, cfg.patch_spacing, cfg.v
    st = env.world_state()
    x, y, th = float(st.x), float(st.y), float(st.heading)
    f = env.current_function()
    out = []
    for i in range(k):
        for j in range(k):
            a, b = (i - (k - 1) / 2) * s, (j - (k - 1) / 2) * s
            px = x + a * math.cos(th) - b * math.sin(th)
            py = y + a * math.sin(th) + b * math.cos(th)
            cx, cy = (float(c) for c in f(np.array(px), np.array(py)))
            out += [(cx * math.cos(th) + cy * math.sin(th)) / v,
                    (-cx * math.sin(th) + cy * math.cos(th)) / v]  # fmt: skip
    return np.array(out)


# -- conformance and config -------------------------------------------------------------
@pytest.mark.parametrize("current_model", ["none", "gradient"])
def test_env_checkers_pass_without_warnings(current_model: str) -> None:
    kwargs = {**PATCH, "current_model": current_model, "patch_size": 3}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make(ENV_ID, **kwargs).unwrapped, skip_render_check=True)
        sb3_check_env(gym.make(ENV_ID, **kwargs), warn=True)


def test_observation_space_shape_and_bounds() -> None:
    for k in (1, 3, 7):
        space = AUVWaypointEnv(**PATCH, patch_size=k).observation_space
        assert space.shape == (11 + 2 * k * k,)
        ext = AUVWaypointEnv(**{**PATCH, "obs_mode": "extended"}).observation_space
        np.testing.assert_array_equal(space.low[:11], ext.low)
        np.testing.assert_array_equal(space.high[:11], ext.high)
        assert np.all(space.low[11:] == -10.0) and np.all(space.high[11:] == 10.0)
    assert AUVConfig().patch_size == 5 and AUVConfig().patch_spacing == 0.1


@pytest.mark.parametrize(
    ("field", "value"),
    [("patch_size", 4), ("patch_size", 0), ("patch_size", 17), ("patch_size", 3.0),
     ("patch_size", True), ("patch_spacing", 0.0), ("patch_spacing", math.nan),
     ("patch_spacing", "0.1"), ("obs_mode", "patches")],
)  # fmt: skip
def test_bad_patch_config_names_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        AUVConfig(**{field: value})


def test_patch_size_is_make_only_and_spacing_per_episode() -> None:
    env = AUVWaypointEnv(**PATCH)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="patch_size"):
        env.reset(seed=1, options={"config": {"patch_size": 3}})
    env.reset(seed=1, options={"config": {"patch_size": 5}})  # unchanged: allowed
    wide, _ = env.reset(seed=1, options={"config": {"patch_spacing": 0.3}})
    np.testing.assert_allclose(wide[11:], patch_by_hand(env), rtol=0, atol=1e-6)
    narrow, _ = env.reset(seed=1, options={"config": {}})
    assert not np.allclose(wide[11:], narrow[11:])


# -- the patch is the current at the rotated grid, rotated ------------------------------
def test_patch_equals_current_function_on_the_rotated_grid() -> None:
    env = AUVWaypointEnv(**PATCH, patch_size=5, patch_spacing=0.07)
    obs, _ = env.reset(seed=3)
    checked = 0
    for t in range(150):
        if t % 10 == 0:
            np.testing.assert_allclose(obs[11:], patch_by_hand(env), rtol=0, atol=2e-6)
            checked += 1
        obs, _, term, trunc, _ = env.step(steer(obs))
        if term or trunc:
            obs, _ = env.reset()
    assert checked == 15
    assert np.abs(obs[11:]).max() > 0.05, "the test needs a current that varies"
    # the centre point is the vehicle's own position: the extended obs's local current
    np.testing.assert_allclose(obs[11 + 24 : 11 + 26], obs[4:6], rtol=0, atol=1e-6)


def test_patch_helper_geometry_and_rotation_at_heading_pi_over_2() -> None:
    """Uniform current east (c, 0) seen heading north: forward 0, left -c (the current
    flows to the vehicle's right). A linear current (X, Y) pins the grid points: point
    (i, j) at heading pi/2 lies at (x - b_j, y + a_i)."""
    cfg = AUVConfig(obs_mode="patch", patch_size=3, patch_spacing=0.2, v=0.5)
    off = common.patch_offsets(cfg)
    th = math.pi / 2
    uniform = common.patch_features(lambda X, Y: (0.3 + 0 * X, 0 * Y), 1.0, 2.0, th, off, v=0.5)
    np.testing.assert_allclose(uniform.reshape(9, 2), [[0.0, -0.6]] * 9, atol=1e-12)
    linear = common.patch_features(lambda X, Y: (X, Y), 1.0, 2.0, th, off, v=1.0)
    a = np.array([-0.2, 0.0, 0.2])
    want = []
    for ai in a:
        for bj in a:
            px, py = 1.0 - bj, 2.0 + ai  # world point
            want += [py, -px]  # (px, py) rotated by -pi/2: forward = y, left = -x
    np.testing.assert_allclose(linear, want, atol=1e-12)
    # batched: (num_envs, 1) columns give one row per env, equal to the scalar call
    xs, ys, ths = np.array([[1.0], [0.3]]), np.array([[2.0], [-1.0]]), np.array([[th], [0.4]])
    rows = common.patch_features(lambda X, Y: (X * Y, X - Y), xs, ys, ths, off, v=2.0)
    for n in range(2):
        one = common.patch_features(lambda X, Y: (X * Y, X - Y), xs[n, 0], ys[n, 0], ths[n, 0],
                                    off, v=2.0)  # fmt: skip
        np.testing.assert_allclose(rows[n], one, rtol=1e-14)


def test_patch_is_zero_without_currents() -> None:
    env = AUVWaypointEnv(obs_mode="patch")
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(np.array([0.5], dtype=np.float32))
    assert obs.shape == (61,) and np.all(obs[11:] == 0.0)


# -- determinism and vector == single ---------------------------------------------------
def test_same_seed_same_patch_episode() -> None:
    def run(seed: int) -> np.ndarray:
        env = AUVWaypointEnv(**PATCH, patch_size=3)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(200):
            obs, _, term, trunc, _ = env.step(steer(obs))
            out.append(obs)
            if term or trunc:
                obs, _ = env.reset()
        return np.array(out)

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("current_model", ["gradient", "stream"])
def test_vector_patch_equals_single_step_for_step(current_model: str) -> None:
    kw = {
        **PATCH, "current_model": current_model, "patch_size": 3, "max_time": 3.0,
        "random_mission_waypoints": 3, "random_mission_min_step": 0.15, "v_r": 0.4,
        "noise_chunk": 7,
    }  # fmt: skip
    seeds = [21, 22, 23]
    n_steps = 300
    venv = AUVWaypointVectorEnv(len(seeds), **kw)
    obs, _ = venv.reset(seed=seeds)
    vec, done = [obs], 0
    for _ in range(n_steps):
        obs, _, term, trunc, _ = venv.step(steer(obs))
        vec.append(obs)
        done += int((term | trunc).sum())
    assert done > 4, "the test should cross autoresets"
    for i, s in enumerate(seeds):
        env = AUVWaypointEnv(**kw)
        o, _ = env.reset(seed=s)
        single, pending = [o], False
        for _ in range(n_steps):
            if pending:  # NEXT_STEP autoreset
                o, _ = env.reset()
                pending = False
            else:
                o, _, term, trunc, _ = env.step(steer(o))
                pending = term or trunc
            single.append(o)
        np.testing.assert_allclose(np.array(single), np.array(vec)[:, i], rtol=0, atol=2e-6)


# -- the single env's current_placement option ------------------------------------------
def test_fixed_placement_single_equals_vector_subenv() -> None:
    kw = {**PATCH, "patch_size": 3, "random_mission_waypoints": 2}
    fixed = [(3, 0.25, 1.1, 5), (0, 1.5, 0.0, 2)]
    venv = AUVWaypointVectorEnv(2, **kw)
    obs, _ = venv.reset(seed=[40, 41], options={"current_placements": fixed})
    vec = [obs]
    for _ in range(120):
        obs, *_ = venv.step(steer(obs))
        vec.append(obs)
    for i, p in enumerate(fixed):
        env = AUVWaypointEnv(**kw)
        o, _ = env.reset(seed=40 + i, options={"current_placement": p})
        assert env.current_placement == p
        single = [o]
        for _ in range(120):  # up to the episode's end (the vector env then draws again)
            o, _, term, trunc, _ = env.step(steer(o))
            single.append(o)
            if term or trunc:
                break
        assert len(single) > 60
        got = np.array(vec)[: len(single), i]
        np.testing.assert_allclose(np.array(single), got, rtol=0, atol=2e-6)


def test_fixed_placement_keeps_the_seeds_draws() -> None:
    """The placement is still drawn: mission, heading and noise are the seed's."""
    env = AUVWaypointEnv(**GP)
    env.reset(seed=9)
    drawn = env.current_placement
    start = (env.waypoints.copy(), env.world_state().heading)
    fixed = ((drawn[0] + 1) % 16, 0.5, 0.5, (drawn[3] + 1) % 8)
    env.reset(seed=9, options={"current_placement": fixed})
    assert env.current_placement == fixed
    np.testing.assert_array_equal(env.waypoints, start[0])
    assert env.world_state().heading == start[1]
    # the next (unfixed) reset draws again
    env.reset()
    assert env.current_placement != fixed


@pytest.mark.parametrize(
    ("value", "match"),
    [((16, 0.0, 0.0, 0), "field"), ((0, -0.1, 0.0, 0), "shift_x"),
     ((0, 0.0, 1.6, 0), "shift_y"), ((0, 0.0, 0.0, 8), "symmetry"),
     ((0, 0.0, 0.0), "current_placement"), ("0000", "current_placement"),
     ((0, math.nan, 0.0, 0), "shift_x"), ((0.0, 0.0, 0.0, 0), "field")],
)  # fmt: skip
def test_bad_placement_is_refused_and_changes_nothing(value: object, match: str) -> None:
    env, twin = AUVWaypointEnv(**GP), AUVWaypointEnv(**GP)
    env.reset(seed=2)
    twin.reset(seed=2)
    a = np.array([0.3], dtype=np.float32)
    env.step(a)
    twin.step(a)
    with pytest.raises(ValueError, match=match):
        env.reset(seed=5, options={"current_placement": value})
    np.testing.assert_array_equal(env.step(a)[0], twin.step(a)[0])


def test_placement_needs_currents() -> None:
    env = AUVWaypointEnv()
    with pytest.raises(ValueError, match="current_placement needs a config with currents"):
        env.reset(seed=0, options={"current_placement": (0, 0.0, 0.0, 0)})
