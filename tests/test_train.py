"""PPO training pieces: hyperparameters, a smoke run with resume, and the shipped models."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3 import PPO

import auv_gym  # noqa: F401
from auv_gym.config import AUVConfig
from baselines.training import (
    PRESETS,
    TrainArgs,
    git_commit,
    git_dirty,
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


def test_every_preset_has_hyperparameters_with_valid_env_keywords() -> None:
    for s in PRESETS:
        hp = load_hyperparams(s)
        assert s.startswith(hp.env_kwargs["obs_mode"])  # "patch_strong" is a patch preset
        assert hp.n_envs >= 1 and hp.n_timesteps >= 1
        assert "env_kwargs" not in hp.ppo_kwargs and "n_envs" not in hp.ppo_kwargs
    with pytest.raises(ValueError, match="preset"):
        load_hyperparams("no-such-preset")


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
    common: dict[str, Any] = dict(preset="tiny", hyperparams=str(hp), runs_dir=str(tmp_path / "runs"),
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
    assert record["git_commit"] == git_commit() and record["git_dirty"] is git_dirty()
    saved = json.loads((run / "args.json").read_text())
    assert saved["args"]["preset"] == "tiny" and saved["hyperparams"]["n_envs"] == 2
    # The evaluation env runs at the env's default dt, not the training dt.
    assert "dt" not in record["eval_env_kwargs"] and record["train_dt"] == 0.05

    ckpt = run / "checkpoints" / "ppo_128_steps.zip"
    res2 = train(TrainArgs(**common, total_timesteps=512, resume=str(ckpt)), command="pytest")
    rec2 = json.loads((res2.run_dir / "model.json").read_text())
    assert rec2["resumed_from"] == str(ckpt)
    assert 512 <= res2.total_timesteps < 512 + 2 * 64 * 2  # continued from 128, not from 0


def test_the_record_says_when_the_tree_differs_from_its_commit(tmp_path: Path) -> None:
    # before: a record named HEAD alone, also when the code that ran was uncommitted
    def git(*args: str) -> str:
        cmd = ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args]
        return subprocess.run(cmd, cwd=repo, check=True, capture_output=True, text=True).stdout

    repo = tmp_path / "repo"
    (repo / "pkg").mkdir(parents=True)
    assert git_commit(repo) == "" and git_dirty(repo) is None  # not a checkout (yet)
    git("init", "-q")
    code = repo / "pkg" / "mod.py"
    code.write_text("X = 1\n")
    git("add", "pkg/mod.py")
    git("commit", "-qm", "one")
    head = git("rev-parse", "HEAD").strip()
    assert git_commit(repo / "pkg") == head and len(head) == 40
    assert git_dirty(repo / "pkg") is False
    code.write_text("X = 2\n")  # edited, not staged
    assert git_dirty(repo) is True and git_commit(repo) == head
    git("add", "pkg/mod.py")  # staged, not committed
    assert git_dirty(repo) is True
    git("commit", "-qm", "two")
    assert git_dirty(repo) is False and git_commit(repo) == git("rev-parse", "HEAD").strip() != head
    (repo / "run_out.json").write_text("{}")  # an untracked output is not a code change
    assert git_dirty(repo) is False


def test_train_args_parser_round_trips_and_validates() -> None:
    from baselines.cli import build_parser, train_args

    args = train_args(build_parser().parse_args(["train", "--preset", "extended", "--seed", "3",
                                                 "--no-progress-bar"]))  # fmt: skip
    assert args.preset == "extended" and args.seed == 3 and args.progress_bar is False
    assert args.name == "ppo-extended-s3"
    with pytest.raises(ValueError, match="seed"):
        TrainArgs(seed=-1)


@pytest.mark.parametrize("preset", PRESETS)
def test_shipped_model_loads_with_ppo_load_alone_and_acts_on_raw_observations(preset: str) -> None:
    path = shipped_model_path(preset)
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
    if eval_kwargs.get("obs_mode", "paper") != "paper":  # extended and patch: cos, sin phi next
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
    from baselines.training import schedule

    f = schedule("lin_1e-3")
    assert f(1.0) == pytest.approx(1e-3) and f(0.25) == pytest.approx(2.5e-4) and f(0.0) == 0.0
    assert schedule(3e-4) == 3e-4
    with pytest.raises(ValueError, match="learning_rate"):
        schedule("cos_1e-3")


def test_seeded_eval_callback_repeats_the_same_episodes(tmp_path: Path) -> None:
    from baselines.training import SeededEvalCallback, make_eval_env, make_train_env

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


def _tiny_common(tmp_path: Path, run_name: str) -> dict[str, Any]:
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump(TINY))
    return dict(preset="tiny", hyperparams=str(hp), runs_dir=str(tmp_path / "runs"),
                checkpoint_freq=128, eval_freq=128, n_eval_episodes=2, eval_envs=2,
                progress_bar=False, tensorboard=False, run_name=run_name)  # fmt: skip


def _npz(path: Path) -> tuple[np.ndarray, np.ndarray]:
    with np.load(path) as data:
        return np.asarray(data["timesteps"]), np.asarray(data["results"])


def _ret_count(path: Path) -> float:
    import pickle

    with open(path, "rb") as fh:
        return float(pickle.load(fh).ret_rms.count)


def test_resume_continues_evaluations_best_model_statistics_and_wall_time(tmp_path: Path) -> None:
    from baselines.training import checkpoint_wall_time, vecnormalize_path

    common = _tiny_common(tmp_path, "r")
    res = train(TrainArgs(**common, total_timesteps=512), command="pytest")
    run = res.run_dir
    steps1, results1 = _npz(run / "eval" / "evaluations.npz")
    np.testing.assert_array_equal(steps1, [128, 256, 384, 512])
    walls = [checkpoint_wall_time(run / "checkpoints" / f"ppo_{n}_steps.zip") for n in (128, 256)]
    assert walls[0] is not None and walls[1] is not None
    assert 0 < walls[0] < walls[1] <= res.record["wall_time_s"] + 0.05
    # Statistics beside model.zip / best_model.zip, SB3's names beside checkpoints.
    assert vecnormalize_path(run / "model.zip") == run / "vecnormalize.pkl"
    assert vecnormalize_path(run / "eval" / "best_model.zip") == run / "eval" / "vecnormalize.pkl"
    ckpt = run / "checkpoints" / "ppo_256_steps.zip"
    assert vecnormalize_path(ckpt) == run / "checkpoints" / "ppo_vecnormalize_256_steps.pkl"

    # (a) + (d): resume from step 256; the evaluations up to 256 are kept, the later ones
    # (the replaced branch) dropped; the wall time is the checkpoint's plus this run's.
    # A long first stretch (written into the sidecar) makes the sum visible on a tiny run.
    meta = json.loads(ckpt.with_suffix(".json").read_text())
    assert meta["num_timesteps"] == 256 and meta["wall_time_s"] == walls[1]
    ckpt.with_suffix(".json").write_text(json.dumps({**meta, "wall_time_s": 1000.0}))
    res2 = train(TrainArgs(**common, total_timesteps=768, resume=str(ckpt)), command="pytest")
    steps2, results2 = _npz(run / "eval" / "evaluations.npz")
    np.testing.assert_array_equal(steps2, [128, 256, 384, 512, 640, 768])
    np.testing.assert_array_equal(results2[:2], results1[:2])
    means = results2.mean(axis=1)
    best = json.loads((run / "eval" / "best_model.json").read_text())
    assert best["mean_reward"] == pytest.approx(means.max())
    assert best["num_timesteps"] == steps2[int(np.argmax(means))]
    rec = res2.record
    assert rec["wall_time_s"] == pytest.approx(1000.0 + rec["wall_time_this_run_s"], abs=0.15)
    assert checkpoint_wall_time(run / "model.zip") == rec["wall_time_s"]
    later = checkpoint_wall_time(run / "checkpoints" / "ppo_384_steps.zip")
    assert later is not None and later > 1000.0

    # (b): resuming from model.zip continues the reward statistics (not fresh ones).
    count = _ret_count(run / "vecnormalize.pkl")
    train(TrainArgs(**common, total_timesteps=1024, resume=str(run / "model.zip")),
          command="pytest")  # fmt: skip
    assert _ret_count(run / "vecnormalize.pkl") == pytest.approx(count + 256, abs=4)
    # ...and a checkpoint without statistics is refused when rewards are normalised.
    lone = tmp_path / "lone" / "model.zip"
    lone.parent.mkdir()
    lone.write_bytes((run / "model.zip").read_bytes())
    with pytest.raises(ValueError, match="normalisation"):
        train(TrainArgs(**{**common, "run_name": "lone-resumed"}, total_timesteps=2048,
                        resume=str(lone)), command="pytest")  # fmt: skip

    # (c): nothing left to train -> an error, and the newer model.zip is left alone.
    before = (run / "model.zip").read_bytes()
    with pytest.raises(ValueError, match="total_timesteps"):
        train(TrainArgs(**common, total_timesteps=1024, resume=str(run / "model.zip")),
              command="pytest")  # fmt: skip
    assert (run / "model.zip").read_bytes() == before
    assert not [p for p in run.rglob("*") if ".tmp" in p.name or "partial" in p.name]
    assert not (run / "eval" / ".staging").exists()  # SB3's in-place npz, moved into place


def test_eval_callback_resume_keeps_the_earlier_curve_and_best(tmp_path: Path) -> None:
    from baselines.training import SeededEvalCallback, make_eval_env

    eval_dir = tmp_path / "eval"
    eval_dir.mkdir()
    np.savez(eval_dir / "evaluations.npz", timesteps=[100, 200, 300],
             results=[[1.0, 3.0], [5.0, 7.0], [9.0, 9.0]],
             ep_lengths=[[10, 10], [10, 10], [10, 10]])  # fmt: skip
    (eval_dir / "best_model.json").write_text(json.dumps({"num_timesteps": 300}))
    (eval_dir / "best_model.zip").write_bytes(b"old")
    env = make_eval_env(TINY["tiny"]["env_kwargs"], 2, 0)
    cb = SeededEvalCallback(0, env, n_eval_episodes=2, eval_freq=1, log_path=str(eval_dir),
                            best_model_save_path=str(eval_dir), verbose=0)  # fmt: skip
    cb.resume_from(200)
    assert cb.evaluations_timesteps == [100, 200]
    assert cb.evaluations_results == [[1.0, 3.0], [5.0, 7.0]]
    assert cb.best_mean_reward == 6.0
    # The best model came from the replaced branch (step 300): moved aside, not kept as best.
    assert not (eval_dir / "best_model.zip").exists()
    assert (eval_dir / "best_model.replaced_300.zip").read_bytes() == b"old"


class _Saver:
    """A model whose ``save`` writes part of a file, then fails (a crash mid-save)."""

    def save(self, fh: Any) -> None:
        fh.write(b"partial")
        raise RuntimeError("disk full")


def test_saves_are_atomic_and_clean_up_on_failure(tmp_path: Path) -> None:
    from baselines.training import save_model_atomic, ship_model

    path = tmp_path / "model.zip"
    path.write_bytes(b"good model")
    with pytest.raises(RuntimeError, match="disk full"):
        save_model_atomic(_Saver(), path)
    assert path.read_bytes() == b"good model"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]

    models = tmp_path / "models"
    src = tmp_path / "src.zip"
    src.write_bytes(b"weights")
    dest = ship_model(src, "paper", {"seed": 1}, models_dir=models)
    assert dest.read_bytes() == b"weights"
    assert json.loads(dest.with_suffix(".json").read_text()) == {"seed": 1}
    assert sorted(p.name for p in models.iterdir()) == ["ppo_paper.json", "ppo_paper.zip"]
    with pytest.raises(FileNotFoundError):
        ship_model(tmp_path / "missing.zip", "paper", {"seed": 2}, models_dir=models)
    assert dest.read_bytes() == b"weights"  # the shipped pair is untouched
    assert json.loads(dest.with_suffix(".json").read_text()) == {"seed": 1}
    assert sorted(p.name for p in models.iterdir()) == ["ppo_paper.json", "ppo_paper.zip"]
