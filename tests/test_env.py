"""AUVWaypoint-v0: API conformance, determinism, physics statistics, episode logic."""

from __future__ import annotations

import math
import typing
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.config import AUVConfig
from auv_gym.envs import common

ENV_ID = "AUVWaypoint-v0"


def make_vec(n: int, **kwargs):
    return gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def proportional(obs: np.ndarray) -> np.ndarray:
    """A deterministic feedback that turns toward the target (depends on the state)."""
    return np.clip(3.0 * obs[..., 1:2], -1.0, 1.0).astype(np.float32)


# -- conformance ------------------------------------------------------------------------
@pytest.mark.parametrize("obs_mode", ["paper", "extended"])
@pytest.mark.parametrize("current_model", ["none", "gradient", "stream"])
def test_env_checkers_pass_without_warnings(obs_mode: str, current_model: str) -> None:
    kwargs = {"obs_mode": obs_mode, "current_model": current_model, "current_grid_size": 64}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(ENV_ID, **kwargs)
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(gym.make(ENV_ID, **kwargs), warn=True)


def test_registration_uses_string_entry_points() -> None:
    spec = gym.spec(ENV_ID)
    assert spec.entry_point == "auv_gym.envs.waypoint:AUVWaypointEnv"
    assert spec.vector_entry_point == "auv_gym.envs.vector:AUVWaypointVectorEnv"
    venv = make_vec(3)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (3, 2)
    assert venv.single_action_space == gym.spaces.Box(-1, 1, (1,), np.float32)


# -- bad input --------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("field", "value"),
    [("sigma", -0.1), ("v", 0.0), ("dt", float("nan")), ("n_substeps", 0),
     ("current_model", "vortex"), ("obs_mode", "pixels"), ("r_max", 0.05),
     ("current_grid_size", 63), ("random_mission_min_step", 2.5)],
)  # fmt: skip
def test_invalid_config_names_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        AUVConfig(**{field: value})
    with pytest.raises(ValueError, match=field):
        gym.make(ENV_ID, **{field: value})


def test_unknown_config_field_is_rejected() -> None:
    with pytest.raises(ValueError, match="sigmaa"):
        gym.make(ENV_ID, sigmaa=0.1)


def test_bad_mission_and_actions() -> None:
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match="mission"):
        env.reset(options={"mission": [[0, 0]]})
    with pytest.raises(ValueError, match="leg 0 -> 1"):
        env.reset(options={"mission": [[0, 0], [10, 0]]})
    with pytest.raises(ValueError, match="finite"):
        env.reset(options={"mission": [[0, 0], [np.nan, 0]]})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"mision": [[0, 0], [1, 0]]})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan], dtype=np.float32))
    venv = make_vec(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.array([[0.0], [np.inf]], dtype=np.float32))


def test_out_of_range_actions_are_clipped() -> None:
    runs = []
    for u in (1.0, 7.5):
        env = gym.make(ENV_ID)
        env.reset(seed=3)
        obs = [env.step(np.array([u], dtype=np.float32))[0] for _ in range(50)]
        runs.append(np.array(obs))
    np.testing.assert_array_equal(runs[0], runs[1])


# -- determinism and common random numbers ----------------------------------------------
def rollout_single(seed: int, n_steps: int, policy=proportional, **kwargs) -> list[np.ndarray]:
    env = gym.make(ENV_ID, **kwargs)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(n_steps):
        obs, _, term, trunc, _ = env.step(policy(obs))
        out.append(obs)
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return out


@pytest.mark.parametrize("current_model", ["none", "gradient"])
def test_same_seed_same_episode(current_model: str) -> None:
    kw = {"current_model": current_model, "current_grid_size": 64}
    a = rollout_single(5, 300, **kw)
    b = rollout_single(5, 300, **kw)
    c = rollout_single(6, 300, **kw)
    np.testing.assert_array_equal(np.array(a), np.array(b))
    assert not np.array_equal(np.array(a), np.array(c))


@pytest.mark.parametrize(
    ("current_model", "extra"),
    [("none", {}), ("gradient", {}),
     ("stream", {"n_substeps": 3, "obs_mode": "extended"})],
)  # fmt: skip
def test_vector_subenv_reproduces_single_env(current_model: str, extra: dict) -> None:
    """Sub-env i seeded with s_i matches the single env seeded with s_i step for step,
    through terminations and autoresets, although the others act and reset differently."""
    kw = {
        "current_model": current_model, "current_grid_size": 64, "max_time": 3.0,
        "random_mission_waypoints": 2, "random_mission_min_step": 0.15, "v_r": 0.4,
        "dt": 0.02, "noise_chunk": 7, **extra,
    }  # fmt: skip
    seeds = [11, 12, 13, 14]
    n_steps = 400
    venv = make_vec(len(seeds), **kw)
    obs, _ = venv.reset(seed=seeds)
    # Sub-env 0..3 act differently; each single env below uses its own sub-env's policy.
    gains = np.array([[3.0], [0.5], [-2.0], [1.0]])

    def policy_for(i: int):
        return lambda o: np.clip(gains[i] * o[..., 1:2], -1, 1).astype(np.float32)

    vec_obs = [obs]
    vec_done = []
    for _ in range(n_steps):
        obs, _, term, trunc, _ = venv.step(np.clip(gains * obs[:, 1:2], -1, 1))
        vec_obs.append(obs)
        vec_done.append(term | trunc)
    assert np.array(vec_done).sum() > 8, "the test should cross several autoresets"
    for i, s in enumerate(seeds):
        env = gym.make(ENV_ID, **kw)
        o, _ = env.reset(seed=s)
        single = [o]
        pending_reset = False
        for _ in range(n_steps):
            if pending_reset:  # NEXT_STEP autoreset: this step returns the reset obs
                o, _ = env.reset()
                pending_reset = False
            else:
                o, _, term, trunc, _ = env.step(policy_for(i)(o))
                pending_reset = term or trunc
            single.append(o)
        # NumPy's vectorised cos/atan2 and libm's may differ in the last bit, nothing more.
        np.testing.assert_allclose(np.array(single), np.array(vec_obs)[:, i], rtol=0, atol=2e-6)


def _recovered_noise(actions: np.ndarray, seed: int) -> np.ndarray:
    """Noise increments recovered from the world trajectory: (x' - x - v cos(th) dt)."""
    cfg = AUVConfig()
    env = gym.make(ENV_ID, config=cfg)
    _, info = env.reset(seed=seed)
    noise = []
    for a in actions:
        x0, y0 = info["position"]
        th0 = info["heading"]
        _, _, term, trunc, info = env.step(np.array([a], dtype=np.float32))
        x1, y1 = info["position"]
        s = cfg.sigma * math.sqrt(cfg.dt)
        noise.append(
            ((x1 - x0 - cfg.v * math.cos(th0) * cfg.dt) / s,
             (y1 - y0 - cfg.v * math.sin(th0) * cfg.dt) / s)
        )  # fmt: skip
        assert not (term or trunc)
    return np.array(noise)


def test_noise_does_not_depend_on_actions() -> None:
    rng = np.random.default_rng(0)
    a = _recovered_noise(np.zeros(600), seed=9)
    b = _recovered_noise(rng.uniform(-1, 1, 600), seed=9)
    np.testing.assert_allclose(a, b, atol=1e-6)
    # ...and it is standard normal noise (mean within 4 SE, variance within 4 SE).
    assert abs(a.mean()) < 4 / math.sqrt(a.size)
    assert abs(a.var() - 1) < 4 * math.sqrt(2 / a.size)


# -- physics: one small step matches eq. 14-15 (Itô drift included) --------------------
def test_one_step_statistics_match_relative_sde() -> None:
    n, r0, phi0, u = 120_000, 0.25, math.pi / 2, 0.3
    cfg = {"sigma": 0.5, "dt": 1e-3, "noise_chunk": 1}
    c = AUVConfig(**cfg)
    venv = make_vec(n, **cfg)
    obs, _ = venv.reset(seed=1, options={"mission": [[0, 0], [r0, 0]], "heading": -phi0})
    np.testing.assert_allclose(obs[:, 0], r0, rtol=1e-6)
    np.testing.assert_allclose(obs[:, 1], phi0, rtol=1e-6)
    obs, *_ = venv.step(np.full((n, 1), u, dtype=np.float32))
    dr = obs[:, 0].astype(np.float64) - r0
    dphi = obs[:, 1].astype(np.float64) - phi0
    h = c.dt
    ito = c.sigma**2 / (2 * r0)
    mean_r = (-c.v * math.cos(phi0) + ito) * h
    mean_phi = ((c.v / r0) * math.sin(phi0) - u / c.rho_min) * h
    var_r, var_phi = c.sigma**2 * h, (c.sigma / r0) ** 2 * h
    se_r, se_phi = math.sqrt(var_r / n), math.sqrt(var_phi / n)
    assert abs(dr.mean() - mean_r) < 4 * se_r
    assert abs(dphi.mean() - mean_phi) < 4 * se_phi
    # The Itô term is visible: without it the mean would be off by many standard errors.
    assert abs(dr.mean() - (mean_r - ito * h)) > 6 * se_r
    # Variances: SE of a sample variance is var * sqrt(2 / n); O(h) corrections are tiny.
    assert abs(dr.var() - var_r) < 4 * var_r * math.sqrt(2 / n) + 0.02 * var_r
    assert abs(dphi.var() - var_phi) < 4 * var_phi * math.sqrt(2 / n) + 0.02 * var_phi
    # Independence of dw_0 and dw_perp.
    corr = np.corrcoef(dr, dphi)[0, 1]
    assert abs(corr) < 4 / math.sqrt(n) + 0.02


# -- episode logic ----------------------------------------------------------------------
def straight_run(mission, heading: float = 0.0, **kwargs):
    env = gym.make(ENV_ID, sigma=0.0, **kwargs)
    obs, info = env.reset(seed=0, options={"mission": mission, "heading": heading})
    infos, rewards = [info], []
    term = trunc = False
    while not (term or trunc):
        obs, r, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
        rewards.append(r)
        infos.append(info)
    return infos, np.array(rewards), term, trunc


def test_handover_and_reward_sum_on_a_straight_line() -> None:
    cfg = AUVConfig()
    step = cfg.v * cfg.dt
    # p3 lies inside p2's ball when p2 is reached: both are handed over in one step.
    mission = [[0, 0], [1, 0], [0.95, 0.0], [2, 0]]
    infos, rewards, term, trunc = straight_run(mission)
    assert term and not trunc and infos[-1]["reason"] == "reached"
    idx = [i["waypoint_index"] for i in infos]
    assert idx[0] == 1 and 2 not in idx and idx[-1] == 3
    first_hand = next(j for j, k in enumerate(idx) if k == 3)
    assert first_hand == math.ceil((1 - cfg.delta) / step - 1e-9)
    n_total = math.ceil((2 - cfg.delta) / step - 1e-9)
    assert len(rewards) == n_total
    assert infos[-1]["waypoints_reached"] == 3
    np.testing.assert_allclose(rewards.sum(), -n_total * cfg.dt, rtol=1e-12)


def test_start_inside_first_ball_hands_over_at_reset() -> None:
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0, options={"mission": [[0, 0], [0.05, 0], [1, 0]]})
    assert info["waypoint_index"] == 2


def test_lost_terminates_with_boundary_penalty() -> None:
    cfg = AUVConfig()
    infos, rewards, term, trunc = straight_run([[0, 0], [1, 0]], heading=math.pi)
    n = math.ceil((cfg.r_max - 1) / (cfg.v * cfg.dt) - 1e-9)
    assert term and not trunc and infos[-1]["reason"] == "lost"
    assert len(rewards) == n
    assert infos[-1]["reward_boundary"] == -cfg.boundary_penalty
    np.testing.assert_allclose(rewards.sum(), -n * cfg.dt - cfg.boundary_penalty, rtol=1e-12)


def test_time_limit_truncates() -> None:
    infos, rewards, term, trunc = straight_run([[0, 0], [1, 0]], heading=math.pi / 2, max_time=1.0)
    assert trunc and not term and infos[-1]["reason"] == "time_limit"
    assert len(rewards) == round(1.0 / AUVConfig().dt)
    assert infos[-1]["time"] == pytest.approx(1.0)


def test_control_cost_term() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.array([-0.5], dtype=np.float32))
    cfg = AUVConfig()
    assert info["reward_control"] == pytest.approx(-cfg.epsilon * 0.25 * cfg.dt)
    assert r == pytest.approx(-(1 + cfg.epsilon * 0.25) * cfg.dt)


def test_vector_autoreset_next_step() -> None:
    kw = {"sigma": 0.0, "max_time": 0.05, "dt": 0.01}
    venv = make_vec(2, **kw)
    venv.reset(seed=0, options={"mission": [[0, 0], [1, 0]], "heading": 0.0})
    a = np.zeros((2, 1), dtype=np.float32)
    for _ in range(4):
        _, r, term, trunc, _ = venv.step(a)
        assert not trunc.any()
    _, r, term, trunc, info = venv.step(a)
    assert trunc.all() and (info["reason"] == "time_limit").all()
    obs, r, term, trunc, info = venv.step(a)
    assert not (term | trunc).any() and np.all(r == 0)
    assert np.all(info["time"] == 0.0) and np.all(info["waypoint_index"] == 1)
    # Reset options apply to the reset that got them; autoresets draw random missions.
    assert np.all((obs[:, 0] >= 0.3) & (obs[:, 0] < 2.0))


def test_reset_mask_resets_only_selected() -> None:
    venv = make_vec(3, sigma=0.0)
    venv.reset(seed=0, options={"mission": [[0, 0], [2, 0]], "heading": 0.0})
    for _ in range(10):
        venv.step(np.zeros((3, 1), dtype=np.float32))
    obs, info = venv.reset(options={"reset_mask": np.array([True, False, False])})
    assert info["time"][0] == 0.0 and np.all(info["time"][1:] > 0)


def test_mission_object_and_per_episode_config() -> None:
    class Plan:
        waypoints = np.array([[0.0, 0.0], [1.0, 1.0]])

    env = gym.make(ENV_ID, mission=Plan())
    obs, _ = env.reset(seed=0)
    assert obs[0] == pytest.approx(math.sqrt(2), rel=1e-6)
    env.reset(seed=0, options={"config": {"dt": 0.05}})
    _, r, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert r == pytest.approx(-0.05)
    env.reset(seed=0)
    _, r, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert r == pytest.approx(-0.05)  # the override stays until a reset passes "config"
    env.reset(seed=0, options={"config": {}})
    _, r, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert r == pytest.approx(-AUVConfig().dt)  # {} restores the make-time config
    with pytest.raises(ValueError, match="obs_mode"):
        env.reset(options={"config": {"obs_mode": "extended"}})


def test_random_missions_are_feasible() -> None:
    cfg = AUVConfig()
    env = gym.make(ENV_ID)
    for s in range(20):
        env.reset(seed=s)
        wp = env.unwrapped.waypoints
        legs = np.hypot(*np.diff(wp, axis=0).T)
        assert wp.shape == (cfg.random_mission_waypoints, 2)
        assert np.all(legs >= cfg.random_mission_min_step) and np.all(legs < cfg.v_r)


def test_extended_observation_components() -> None:
    env = gym.make(ENV_ID, obs_mode="extended", sigma=0.0)
    obs, _ = env.reset(seed=0, options={"mission": [[0, 0], [1, 0], [1, 1]], "heading": 0.0})
    assert obs.shape == (11,)
    np.testing.assert_allclose(obs[:4], [1, 0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(obs[4:6], 0.0)  # no currents
    np.testing.assert_allclose(obs[6:9], [1 / 2.0, 1 / 2.0, 1.0], atol=1e-6)  # (1, 1)/v_r
    np.testing.assert_allclose(obs[9:], 0.0)


def test_rgb_render_draws_the_mission_where_it_is() -> None:
    """Known features at known pixels: the target's dashed delta-circle in tab:red, the
    trajectory in the first line colour (tab:blue) from the start, the vehicle as a black
    dot at its position, white paper elsewhere (map -> pixel by the axes' transform)."""
    env = gym.make(ENV_ID, render_mode="rgb_array", sigma=0.0)
    env.reset(seed=0, options={"mission": [[0, 0], [1, 0]], "heading": 0.0})
    for _ in range(10):
        env.step(np.zeros(1, dtype=np.float32))
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    ax = env.unwrapped._renderer.ax

    def window(x: float, y: float, half: int = 2) -> np.ndarray:
        px, py = ax.transData.transform((x, y))
        i, j = int(round(frame.shape[0] - py)), int(round(px))
        return frame[i - half : i + half + 1, j - half : j + half + 1].reshape(-1, 3).astype(int)

    def has_red(w: np.ndarray) -> bool:
        return bool(np.any((w[:, 0] > 200) & (w[:, 0] - w[:, 1] > 90) & (w[:, 0] - w[:, 2] > 90)))

    delta = env.unwrapped.config.delta
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    on_circle = [has_red(window(1 + delta * np.cos(a), delta * np.sin(a))) for a in angles]
    assert sum(on_circle) >= 16  # dashed: most, not all, of the circle is inked
    # inside and outside the circle, off the dotted mission line: blank paper
    for x, y in ((1.0, 0.5 * delta), (1.0, 2 * delta), (0.5, 0.3)):
        assert (window(x, y, 1) == 255).all()
    x_end = env.unwrapped.world_state().x
    blue = window(0.5 * float(x_end), 0.0, 1)
    assert np.any(blue[:, 2] - blue[:, 0] > 60)  # the trajectory, tab:blue
    assert (window(float(x_end), 0.0, 0) < 40).all()  # the vehicle marker, black
    env.close()


def test_noise_is_shared_with_and_without_currents() -> None:
    """A negligible GP current gives the no-current trajectory: the draws line up."""
    a = rollout_single(4, 200, current_model="none")
    b = rollout_single(
        4, 200, current_model="gradient", current_strength=1e-9, current_grid_size=64
    )
    np.testing.assert_allclose(np.array(a), np.array(b), atol=1e-5)


def test_masked_reset_leaves_running_subenvs_untouched() -> None:
    kw = {"mission": [[0, 0], [2, 0]], "noise_chunk": 8, "current_model": "gradient",
          "current_grid_size": 64}  # fmt: skip
    venv = make_vec(2, **kw)
    venv.reset(seed=[10, 11], options={"heading": 0.0})
    a = np.zeros((2, 1), dtype=np.float32)
    traj = []
    for k in range(20):
        if k == 5:
            venv.reset(options={"reset_mask": np.array([True, False])})
        traj.append(venv.step(a)[0][1])
    env = gym.make(ENV_ID, **kw)
    env.reset(seed=11, options={"heading": 0.0})
    single = [env.step(a[1])[0] for _ in range(20)]
    np.testing.assert_allclose(np.array(traj), np.array(single), rtol=0, atol=2e-6)
    with pytest.raises(ValueError, match="full reset"):
        venv.reset(options={"reset_mask": np.array([True, False]), "config": {"sigma": 0.1}})


def test_mission_already_done_at_reset_ends_on_first_step_in_both_envs() -> None:
    m = [[0, 0], [0.02, 0], [0.0, 0.03]]
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0, options={"mission": m})
    assert info["reason"] == "" and info["waypoint_index"] == 2
    _, r1, term1, _, info1 = env.step(np.zeros(1, dtype=np.float32))
    venv = make_vec(1)
    venv.reset(seed=0, options={"mission": m})
    _, r2, term2, _, info2 = venv.step(np.zeros((1, 1), dtype=np.float32))
    assert term1 and term2[0] and info1["reason"] == info2["reason"][0] == "reached"
    assert r1 == pytest.approx(r2[0])


def test_extended_observation_reports_the_local_current() -> None:
    env = gym.make(ENV_ID, obs_mode="extended", current_model="gradient", current_grid_size=64,
                   current_strength=0.8)  # fmt: skip
    obs, info = env.reset(seed=2)
    for _ in range(30):
        obs, *_, info = env.step(np.array([0.3], dtype=np.float32))
    u = env.unwrapped
    x, y = info["position"]
    cx, cy = u.current_bank.placement_velocity(u.current_placement, np.array([x]), np.array([y]))
    th, v = info["heading"], u.config.v
    fwd = (math.cos(th) * cx[0] + math.sin(th) * cy[0]) / v
    left = (-math.sin(th) * cx[0] + math.cos(th) * cy[0]) / v
    assert abs(fwd) + abs(left) > 0.05  # a real current is present
    np.testing.assert_allclose(obs[4:6], [fwd, left], rtol=1e-5, atol=1e-6)


def test_misuse_raises() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="exactly one value"):
        env.step(np.array([0.5, 0.9], dtype=np.float32))
    venv = make_vec(2)
    with pytest.raises(RuntimeError, match="before reset"):
        venv.step(np.zeros((2, 1), dtype=np.float32))
    obs_a, _ = venv.reset(seed=np.int64(3))
    obs_b, _ = venv.reset(seed=3)
    np.testing.assert_array_equal(obs_a, obs_b)
    with pytest.raises(ValueError, match="random_mission_min_step"):
        AUVConfig(r_max=0.35)


# -- privileged access (world state and the true current) ------------------------------
@pytest.mark.parametrize("model", ["gradient", "stream"])
def test_current_function_is_the_current_the_dynamics_apply(model: str) -> None:
    """Without noise one step moves by (v cos th + c_x, v sin th + c_y) dt, c at the start."""
    env = gym.make(ENV_ID, sigma=0.0, current_model=model, current_grid_size=64,
                   current_strength=0.8)  # fmt: skip
    u = env.unwrapped
    env.reset(seed=3, options={"mission": [[0, 0], [1.5, 0.5]]})
    f = u.current_function()
    assert f is not None
    v, dt = u.config.v, u.config.dt
    for k in range(25):
        s0 = u.world_state()
        x0, y0, th0 = float(s0.x), float(s0.y), float(s0.heading)
        cx, cy = f(np.array([x0]), np.array([y0]))
        env.step(np.array([0.5 * math.sin(k)], dtype=np.float32))
        s1 = u.world_state()
        assert abs(cx[0]) + abs(cy[0]) > 1e-3  # a real current
        np.testing.assert_allclose(float(s1.x) - x0, (v * math.cos(th0) + cx[0]) * dt, atol=1e-14)
        np.testing.assert_allclose(float(s1.y) - y0, (v * math.sin(th0) + cy[0]) * dt, atol=1e-14)
    # arrays of any shape, the same values point by point
    xs, ys = np.meshgrid(np.linspace(-1, 1, 4), np.linspace(0, 2, 3))
    gx, gy = f(xs, ys)
    assert gx.shape == gy.shape == (3, 4)
    px, py = f(xs.ravel(), ys.ravel())
    np.testing.assert_array_equal(gx.ravel(), px)
    np.testing.assert_array_equal(gy.ravel(), py)
    assert gym.make(ENV_ID).unwrapped.current_function() is None


def test_vector_world_state_equals_the_single_envs() -> None:
    kw = {"current_model": "gradient", "current_grid_size": 64, "random_mission_waypoints": 3}
    venv = make_vec(3, **kw).unwrapped
    venv.reset(seed=20)
    singles = [gym.make(ENV_ID, **kw) for _ in range(3)]
    for i, e in enumerate(singles):
        e.reset(seed=20 + i)
    rng = np.random.default_rng(1)
    for _ in range(40):
        a = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        venv.step(a)
        for e, ai in zip(singles, a, strict=True):
            e.step(ai)
        ws = venv.world_state()
        assert ws.x.shape == ws.heading.shape == ws.target.shape == (3,)
        for i, e in enumerate(singles):
            s = e.unwrapped.world_state()
            np.testing.assert_allclose([ws.x[i], ws.y[i]], [float(s.x), float(s.y)], atol=1e-12)
            np.testing.assert_allclose(ws.heading[i], float(s.heading), atol=1e-12)
            assert ws.target[i] == s.target == e.unwrapped.target_index
            np.testing.assert_array_equal(venv.mission_waypoints(i), e.unwrapped.waypoints)
            fv, fs = venv.current_function(i), e.unwrapped.current_function()
            pts = np.array([0.3, -0.7]), np.array([1.1, 0.2])
            np.testing.assert_array_equal(np.stack(fv(*pts)), np.stack(fs(*pts)))
    with pytest.raises(ValueError, match="i must be an integer"):
        venv.mission_waypoints(3)
    assert make_vec(2).unwrapped.current_function(0) is None


def test_reasons_are_one_typed_definition_with_the_shipped_strings() -> None:
    """The Literal type, the constants and the tuple agree, and the strings are those in
    shipped result files; a renamed reason (e.g. "timeout") fails here."""
    assert typing.get_args(common.Reason) == common.REASONS
    assert common.REASONS == ("", "reached", "lost", "time_limit")
    assert (common.REASON_RUNNING, common.REASON_REACHED) == ("", "reached")
    assert (common.REASON_LOST, common.REASON_TIME) == ("lost", "time_limit")
