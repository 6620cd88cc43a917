"""AUVConfig.failure_charge: a failed episode's return is minus the benchmark's failure
charge (docs/MODEL.md §4); off by default, where the reward is the paper's."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.benchmark.costs import failure_cost
from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig

ENV_ID = "AUVWaypoint-v0"
ROOT = Path(__file__).resolve().parents[1]
YAML = ROOT / "results" / "failure_charge" / "ppo_failure_charge.yml"


def run_episode(mission, heading: float, u: float = 0.0, **kwargs):
    """Rewards and infos of one noiseless episode at constant control ``u``."""
    env = gym.make(ENV_ID, sigma=0.0, **kwargs)
    env.reset(seed=0, options={"mission": mission, "heading": heading})
    rewards, infos = [], []
    while True:
        _, r, term, trunc, info = env.step(np.array([u], dtype=np.float32))
        rewards.append(r)
        infos.append(info)
        if term or trunc:
            return np.array(rewards), infos, term, trunc


def charge(epsilon: float, t_max: float, penalty: float) -> float:
    """The mission cost of a failure, restated from its definition: (1 + eps) T_max + B."""
    return (1.0 + epsilon) * t_max + penalty


# -- the return of a failed episode -------------------------------------------------------
def test_lost_episode_returns_minus_the_failure_charge() -> None:
    cfg = AUVConfig()
    mission = [[0, 0], [1, 0]]
    on, infos, term, trunc = run_episode(mission, math.pi, failure_charge=True)
    off, _, _, _ = run_episode(mission, math.pi)
    n = math.ceil((cfg.r_max - 1) / (cfg.v * cfg.dt) - 1e-9)  # straight away from the target
    assert term and not trunc and infos[-1]["reason"] == "lost" and len(on) == len(off) == n
    expected = -charge(0.1, 60.0, 100.0)  # one leg: T_max = time_per_leg
    assert math.fsum(on) == pytest.approx(expected, rel=1e-13, abs=0)
    # Off: the paper's return -(n dt + B), 49 above; on, the difference comes in the last step.
    assert math.fsum(off) == pytest.approx(-n * cfg.dt - 100.0, rel=1e-12)
    np.testing.assert_array_equal(on[:-1], off[:-1])
    assert infos[-1]["reward_failure"] == pytest.approx(expected + n * cfg.dt + 100.0, rel=1e-12)
    assert infos[-1]["reward_boundary"] == -100.0
    assert all(i["reward_failure"] == 0.0 for i in infos[:-1])


@pytest.mark.parametrize(("u", "kwargs", "t_max"), [
    (0.5, {"time_per_leg": 0.5}, 1.0),  # three points: T_max = 2 legs x 0.5
    (-1.0, {"max_time": 1.3}, 1.3),     # max_time overrides the legs
])  # fmt: skip
def test_time_limit_episode_returns_minus_the_failure_charge(u, kwargs, t_max) -> None:
    mission = [[0, 0], [1, 0], [1, 1]]
    on, infos, term, trunc = run_episode(mission, math.pi / 2, u, failure_charge=True, **kwargs)
    off, _, _, _ = run_episode(mission, math.pi / 2, u, **kwargs)
    assert trunc and not term and infos[-1]["reason"] == "time_limit"
    assert len(on) == round(t_max / 0.02)
    assert math.fsum(on) == pytest.approx(-charge(0.1, t_max, 100.0), rel=1e-13, abs=0)
    # The paper's return pays time and control only: -(1 + eps u^2) T_max.
    assert math.fsum(off) == pytest.approx(-(1 + 0.1 * u * u) * t_max, rel=1e-12)
    assert math.fsum(on) == pytest.approx(-failure_cost(AUVConfig(**kwargs), 3), rel=1e-13)


def test_reaching_episode_is_unchanged_by_the_option() -> None:
    """Paired on one seed, with noise and currents: a reached mission's rewards are the
    paper's bit for bit, and the failure term is 0 throughout."""
    kw = {"current_model": "gradient", "current_grid_size": 64, "sigma": 0.05}
    out = {}
    for fc in (False, True):
        env = gym.make(ENV_ID, failure_charge=fc, **kw)
        obs, _ = env.reset(seed=4, options={"mission": [[0, 0], [0.6, 0.2], [0.2, 0.7]]})
        rewards, fails = [], []
        while True:
            obs, r, term, trunc, info = env.step(np.clip(3 * obs[1:2], -1, 1))
            rewards.append(r)
            fails.append(info["reward_failure"])
            if term or trunc:
                break
        assert info["reason"] == "reached"
        out[fc] = np.array(rewards)
        assert not any(fails)
    np.testing.assert_array_equal(out[True], out[False])


# -- single == vector ---------------------------------------------------------------------
def test_vector_env_charges_like_the_single_env() -> None:
    """Sub-env i seeded s_i matches the single env seeded s_i reward for reward through
    reached, lost and time-limit episodes and autoresets; each failed episode returns
    -failure_cost of its own mission."""
    kw = {
        "failure_charge": True, "sigma": 0.4, "max_time": 4.0, "r_max": 0.8, "v_r": 0.6,
        "random_mission_waypoints": 3, "random_mission_min_step": 0.2, "noise_chunk": 7,
    }  # fmt: skip
    seeds, n_steps = [3, 4, 5], 900
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", **kw)
    obs, _ = venv.reset(seed=seeds)
    gains = np.array([[3.0], [-1.0], [0.5]])
    vec_r, reasons = [], []
    for _ in range(n_steps):
        obs, r, term, trunc, info = venv.step(np.clip(gains * obs[:, 1:2], -1, 1))
        vec_r.append(r)
        reasons += list(info["reason"][term | trunc])
    assert {"reached", "lost", "time_limit"} <= set(reasons), "every way to end must occur"
    f = AUVConfig(**kw).failure_cost(3)
    assert f == pytest.approx(charge(0.1, 4.0, 100.0))
    for i, s in enumerate(seeds):
        env = gym.make(ENV_ID, **kw)
        o, _ = env.reset(seed=s)
        single, ret, pending = [], 0.0, False
        for _ in range(n_steps):
            if pending:  # NEXT_STEP autoreset: reward 0
                o, _ = env.reset()
                single.append(0.0)
                pending = False
                continue
            o, r, term, trunc, info = env.step(np.clip(gains[i] * o[1:2], -1, 1))
            single.append(r)
            ret += r
            if term or trunc:
                expected = -f if info["reason"] != "reached" else ret
                assert ret == pytest.approx(expected, rel=1e-12)
                ret, pending = 0.0, True
        # NumPy's vectorised cos/atan2 and libm's may differ in the last bit, nothing more.
        np.testing.assert_allclose(np.array(single), np.array(vec_r)[:, i], rtol=0, atol=1e-9)


def test_checkers_pass_with_the_charge_on() -> None:
    kw = {"failure_charge": True, "obs_mode": "patch", "current_model": "gradient",
          "current_grid_size": 64}  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(gym.make(ENV_ID, **kw).unwrapped, skip_render_check=True)
        sb3_check_env(gym.make(ENV_ID, **kw), warn=True)


def test_sb3_adapter_does_not_bootstrap_a_charged_time_limit() -> None:
    """The charge settles the return, so SB3 must not add gamma V(s_T) to it."""
    from baselines.sb3_vec import NativeVecEnv

    flags = {}
    for fc in (False, True):
        venv = NativeVecEnv.make(2, failure_charge=fc, max_time=0.2)
        venv.reset()
        for _ in range(10):
            _, rewards, dones, infos = venv.step(np.zeros((2, 1), dtype=np.float32))
        assert dones.all() and all(i["reason"] == "time_limit" for i in infos)
        flags[fc] = [i["TimeLimit.truncated"] for i in infos]
        assert rewards[0] == pytest.approx(-charge(0.1, 0.2, 100.0) + 9 * 0.02 if fc else -0.02)
    assert flags == {False: [True, True], True: [False, False]}


# -- configuration ------------------------------------------------------------------------
@pytest.mark.parametrize("value", [1, 0, "yes", None, 1.0])
def test_bad_value_names_the_field(value) -> None:
    with pytest.raises(ValueError, match=r"failure_charge must be a bool"):
        AUVConfig(failure_charge=value)
    with pytest.raises(ValueError, match=r"failure_charge must be a bool"):
        gym.make(ENV_ID, failure_charge=value)


def test_numpy_bool_is_stored_as_bool() -> None:
    assert AUVConfig(failure_charge=np.bool_(True)).failure_charge is True


def test_default_serialisation_has_no_new_field() -> None:
    """Shipped summaries and caches key on the default config: its dict is the fields
    before the option existed, and it round-trips."""
    names = [f.name for f in dataclasses.fields(AUVConfig)]
    default = AUVConfig().to_dict()
    assert "failure_charge" not in default
    assert list(default) == [n for n in names if n != "failure_charge"]
    assert default == {k: v for k, v in dataclasses.asdict(AUVConfig()).items() if k in default}
    on = AUVConfig(failure_charge=True)
    assert on.to_dict()["failure_charge"] is True
    assert AUVConfig(**on.to_dict()) == on and AUVConfig(**default) == AUVConfig()
    # The HJB cache key is the physics only: unchanged by the option.
    assert (
        HJBConfig.from_env_config(on).to_json() == HJBConfig.from_env_config(AUVConfig()).to_json()
    )
    assert json.dumps(AUVConfig(current_model="gradient").to_dict()).count("failure") == 0


def test_informative_env_refuses_the_option() -> None:
    with pytest.raises(ValueError, match=r"failure_charge must be False for AUVInformative"):
        gym.make("AUVInformative-v0", failure_charge=True)


def test_training_preset_turns_it_on() -> None:
    """The measurement's YAML: `patch_strong` is the shipped entry, `patch_strong_charge`
    the same with the charge on, and training builds its env with the option."""
    from baselines.training.envs import make_train_env
    from baselines.training.hyperparams import load_hyperparams

    off = load_hyperparams("patch_strong", YAML)
    on = load_hyperparams("patch_strong_charge", YAML)
    assert off.to_dict() == load_hyperparams("patch_strong").to_dict()
    assert on.env_kwargs == {**off.env_kwargs, "failure_charge": True}
    assert on.ppo_kwargs == off.ppo_kwargs
    venv = make_train_env({**on.env_kwargs, "max_time": 0.1, "current_grid_size": 64}, 2, 0)
    venv.reset()
    for _ in range(2):
        _, rewards, dones, _ = venv.step(np.zeros((2, 1), dtype=np.float32))
    assert dones.all()
    np.testing.assert_allclose(rewards, -charge(0.1, 0.1, 100.0) + 0.05, rtol=1e-6)
