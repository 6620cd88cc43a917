"""PPO training pieces: hyperparameters, a smoke run with resume, and the shipped models."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3 import PPO

import auv_gym  # noqa: F401
from auv_gym.config import AUVConfig
from baselines.train import (
    SETTINGS,
    TrainArgs,
    args_parser,
    load_hyperparams,
    shipped_model_path,
    train,
)

TINY: dict[str, dict[str, Any]] = {
    "tiny": {
        "env_kwargs": {"random_mission_waypoints": 2, "v_r": 0.6, "dt": 0.05, "max_time": 2.0},
        "n_envs": 2,
        "n_timesteps": 256,
        "normalize_reward": True,
        "policy": "MlpPolicy",
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "gamma": 0.99,
        "use_sde": True,
        "policy_kwargs": {"net_arch": [8]},
    }
}


def test_every_setting_has_hyperparameters_with_valid_env_keywords() -> None:
    for s in SETTINGS:
        hp = load_hyperparams(s)
        assert hp.env_kwargs["obs_mode"] == s
        assert hp.n_envs >= 1 and hp.n_timesteps >= 1
        assert "env_kwargs" not in hp.ppo_kwargs and "n_envs" not in hp.ppo_kwargs
    with pytest.raises(ValueError, match="setting"):
        load_hyperparams("no-such-setting")


def test_bad_env_keyword_in_yaml_fails_at_load(tmp_path: Path) -> None:
    path = tmp_path / "bad.yml"
    path.write_text(yaml.safe_dump({"x": {"env_kwargs": {"sigmaa": 0.1}}}))
    with pytest.raises(ValueError, match="sigmaa"):
        load_hyperparams("x", path)
    path.write_text(yaml.safe_dump({"x": {"env_kwargs": {"sigma": -0.1}}}))
    with pytest.raises(ValueError, match="sigma"):
        load_hyperparams("x", path)


def test_training_smoke_writes_the_run_folder_and_resumes(tmp_path: Path) -> None:
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump(TINY))
    common: dict[str, Any] = dict(setting="tiny", hyperparams=str(hp), runs_dir=str(tmp_path / "runs"),
                  checkpoint_freq=128, eval_freq=128, n_eval_episodes=2, eval_envs=2,
                  progress_bar=False, run_name="smoke")  # fmt: skip
    res = train(TrainArgs(**common, total_timesteps=256), command="pytest")
    run = res.run_dir
    for name in ("args.json", "model.zip", "model.json", "vecnormalize.pkl"):
        assert (run / name).is_file(), name
    assert (run / "checkpoints" / "ppo_128_steps.zip").is_file()
    assert (run / "checkpoints" / "ppo_vecnormalize_128_steps.pkl").is_file()
    assert (run / "eval" / "evaluations.npz").is_file()
    assert any((run / "tb").rglob("events.out.tfevents*"))
    record = json.loads((run / "model.json").read_text())
    assert record["total_timesteps"] == res.total_timesteps >= 256
    assert record["seed"] == 0 and record["command"] == "pytest"
    saved = json.loads((run / "args.json").read_text())
    assert saved["args"]["setting"] == "tiny" and saved["hyperparams"]["n_envs"] == 2
    # The evaluation env runs at the env's default dt, not the training dt.
    assert "dt" not in record["eval_env_kwargs"] and record["train_dt"] == 0.05

    ckpt = run / "checkpoints" / "ppo_128_steps.zip"
    res2 = train(TrainArgs(**common, total_timesteps=512, resume=str(ckpt)), command="pytest")
    rec2 = json.loads((res2.run_dir / "model.json").read_text())
    assert rec2["resumed_from"] == str(ckpt)
    assert 512 <= res2.total_timesteps < 512 + 2 * 64 * 2  # continued from 128, not from 0


def test_train_args_parser_round_trips_and_validates() -> None:
    parser = args_parser(TrainArgs, "test")
    args = TrainArgs(**vars(parser.parse_args(["--setting", "extended", "--seed", "3",
                                              "--no-progress-bar"])))  # fmt: skip
    assert args.setting == "extended" and args.seed == 3 and args.progress_bar is False
    assert args.name == "ppo-extended-s3"
    with pytest.raises(ValueError, match="seed"):
        TrainArgs(seed=-1)


@pytest.mark.parametrize("setting", SETTINGS)
def test_shipped_model_loads_with_ppo_load_alone_and_acts_on_raw_observations(setting: str) -> None:
    path = shipped_model_path(setting)
    record = json.loads(path.with_suffix(".json").read_text())
    for key in ("command", "seed", "total_timesteps", "wall_time_s"):
        assert key in record
    model = PPO.load(str(path), device="cpu")
    eval_kwargs = record["eval_env_kwargs"]
    env = gym.make("AUVWaypoint-v0", **eval_kwargs)
    assert model.observation_space.shape == env.observation_space.shape
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (1,) and np.all(np.abs(action) <= 1.0)

    # The geometry (eq. 15, d phi = ((v/r) sin phi - u / rho_min) dt): with the target ahead
    # and to the left (phi > 0) a good policy turns left (u > 0), to the right u < 0.
    dim = int(np.prod(env.observation_space.shape or (0,)))
    probe = np.zeros((2, dim), dtype=np.float32)
    probe[:, 0] = 1.5
    probe[:, 1] = [1.0, -1.0]
    if setting == "extended":
        probe[:, 2] = np.cos(probe[:, 1])
        probe[:, 3] = np.sin(probe[:, 1])
    u, _ = model.predict(probe, deterministic=True)
    assert u[0, 0] > 0.5 and u[1, 0] < -0.5

    # One whole mission at the env's default dt: every target is reached well within time.
    mission = np.array([[0.0, 0.0], [1.5, 0.5], [0.5, 1.5]])
    env = gym.make("AUVWaypoint-v0", **eval_kwargs, mission=mission)
    obs, info = env.reset(seed=1)
    done = False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, term, trunc, info = env.step(action)
        done = term or trunc
    straight = (math.hypot(1.5, 0.5) + math.hypot(1.0, 1.0)) / AUVConfig().v
    assert info["reason"] == "reached" and info["time"] < 2.0 * straight


def test_linear_schedule_strings_and_their_errors() -> None:
    from baselines.train import schedule

    f = schedule("lin_1e-3")
    assert f(1.0) == pytest.approx(1e-3) and f(0.25) == pytest.approx(2.5e-4) and f(0.0) == 0.0
    assert schedule(3e-4) == 3e-4
    with pytest.raises(ValueError, match="learning_rate"):
        schedule("cos_1e-3")


def test_seeded_eval_callback_repeats_the_same_episodes(tmp_path: Path) -> None:
    from baselines.train import SeededEvalCallback, make_eval_env, make_train_env

    kw = TINY["tiny"]["env_kwargs"]
    from stable_baselines3.common.logger import configure

    env = make_train_env(kw, 2, 0, normalize_reward=True)
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=0, device="cpu")
    model.set_logger(configure(None, []))
    eval_env = make_eval_env(kw, 3, 11)
    cb = SeededEvalCallback(
        11, eval_env, n_eval_episodes=3, eval_freq=1, verbose=0, log_path=str(tmp_path)
    )
    cb.init_callback(model)
    cb.on_step()
    cb.on_step()
    first, second = cb.evaluations_results
    assert first == second  # same policy, same seeds: the same three episodes
    # ...and the episodes are not trivially equal to each other.
    assert len(set(first)) > 1
