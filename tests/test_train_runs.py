"""Training runs never mix or lose work: run folders, damaged inputs, what gets shipped,
the recorded command."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from baselines.training import TrainArgs, load_hyperparams, train

#: A training run of a few seconds (two envs, short episodes, a tiny network).
TINY: dict[str, dict[str, Any]] = {
    "tiny": {
        "env_kwargs": {"random_mission_waypoints": 2, "v_r": 0.6, "dt": 0.05, "max_time": 2.0},
        "n_envs": 2,
        "n_timesteps": 256,
        "normalize_reward": True,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": {"net_arch": [8]},
    }
}


def _tiny_common(tmp_path: Path, run_name: str) -> dict[str, Any]:
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump(TINY))
    return dict(preset="tiny", hyperparams=str(hp), runs_dir=str(tmp_path / "runs"),
                checkpoint_freq=128, eval_freq=128, n_eval_episodes=2, eval_envs=2,
                progress_bar=False, tensorboard=False, run_name=run_name)  # fmt: skip


def test_hyperparameter_file_errors_name_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yml"
    bad.write_text("paper: {env_kwargs: [unclosed\n")
    with pytest.raises(ValueError, match="bad.yml.*not valid YAML"):
        load_hyperparams("paper", bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match="preset must be one of"):
        load_hyperparams("paper", bad)
    bad.write_text("paper: 3\n")
    with pytest.raises(ValueError, match="bad.yml: entry 'paper' must be a mapping"):
        load_hyperparams("paper", bad)
    bad.write_text("paper: {n_timesteps: lots}\n")
    with pytest.raises(ValueError, match="n_timesteps"):
        load_hyperparams("paper", bad)
    with pytest.raises(FileNotFoundError):
        load_hyperparams("paper", tmp_path / "missing.yml")


def test_damaged_statistics_and_checkpoints_are_value_errors(tmp_path: Path) -> None:
    from baselines.training import load_checkpoint, load_vecnormalize, make_train_env

    env = make_train_env(TINY["tiny"]["env_kwargs"], 2, 0)
    stats = tmp_path / "vecnormalize.pkl"
    for data in (b"", b"\x80\x04\x95garbage", b"\x80\x04K\x03."):  # empty, broken, an int
        stats.write_bytes(data)
        with pytest.raises(ValueError, match="vecnormalize.pkl"):
            load_vecnormalize(stats, env)
    ckpt = tmp_path / "model.zip"
    ckpt.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(ValueError, match="model.zip"):
        load_checkpoint(ckpt, env)
    env.close()


def test_train_args_refuse_what_would_ship_a_stale_model() -> None:
    with pytest.raises(ValueError, match="eval_freq"):
        TrainArgs(ship=True, ship_best=True, eval_freq=0)
    with pytest.raises(ValueError, match="ship"):
        TrainArgs(ship_best=True)
    for name in ("a/b", "..", " "):
        with pytest.raises(ValueError, match="run_name"):
            TrainArgs(run_name=name)


def test_command_line_is_recorded_without_the_interpreter_path() -> None:
    from baselines.training import command_line

    here = Path(__file__).resolve().parents[1]
    assert command_line(["/usr/x/bin/auv-gym", "train", "--seed", "1"]) == "auv-gym train --seed 1"
    cli_py = str(here / "baselines" / "cli.py")
    assert command_line([cli_py, "train"]) == "python -m baselines.cli train"
    assert command_line(["/elsewhere/train.py", "--a b"]) == "python train.py '--a b'"
    main_py = str(here / "baselines" / "cli" / "__main__.py")
    assert command_line([main_py, "plan"]) == "python -m baselines.cli plan"


def test_a_run_name_is_never_reused_silently(tmp_path: Path) -> None:
    """An existing run is refused, --force starts it over (old files gone), --resume of a
    foreign checkpoint into it is refused, and ship_best ships this run's best model."""
    from baselines.training import check_run_dir

    common = {**_tiny_common(tmp_path, "x"), "eval_freq": 0}
    run = tmp_path / "runs" / "x"
    first = train(TrainArgs(**common, total_timesteps=256), command="pytest")
    old_ckpts = sorted(p.name for p in (run / "checkpoints").iterdir())
    assert "ppo_256_steps.zip" in old_ckpts
    (run / "eval").mkdir()
    stale = run / "eval" / "best_model.zip"  # e.g. from an older run with evaluations
    stale.write_bytes(b"stale")
    model_before = (run / "model.zip").read_bytes()
    with pytest.raises(FileExistsError, match="--force"):
        train(TrainArgs(**common, total_timesteps=256, seed=1), command="pytest")
    assert (run / "model.zip").read_bytes() == model_before and stale.is_file()

    models = tmp_path / "models"
    args = {**common, "checkpoint_freq": 0, "eval_freq": 128, "seed": 1, "force": True,
            "ship": True, "ship_best": True, "models_dir": str(models)}  # fmt: skip
    second = train(TrainArgs(**args, total_timesteps=256), command="pytest")
    assert not (run / "checkpoints").exists() and stale.read_bytes() != b"stale"
    shipped = models / "ppo_tiny.zip"
    assert shipped.read_bytes() == (run / "eval" / "best_model.zip").read_bytes()
    record = json.loads(shipped.with_suffix(".json").read_text())
    assert record["shipped"] == "eval/best_model.zip" and record["seed"] == 1
    assert record["total_timesteps"] == second.record["best_eval_timesteps"]

    # A checkpoint of another run cannot be resumed into this (non-empty) folder...
    foreign = first.run_dir.parent / "other"
    foreign.mkdir()
    ckpt = foreign / "model.zip"
    ckpt.write_bytes(b"x")
    with pytest.raises(FileExistsError, match="another run"):
        check_run_dir(run, resume=ckpt, force=False)
    # ...and --force never deletes the checkpoint being resumed, nor a folder not a run.
    with pytest.raises(ValueError, match="force would delete"):
        check_run_dir(run, resume=run / "model.zip", force=True)
    assert check_run_dir(run, resume=run / "model.zip", force=False) is False
    with pytest.raises(ValueError, match="does not look like a training run"):
        check_run_dir(foreign, resume=None, force=True)
    assert ckpt.read_bytes() == b"x"


def test_ship_best_refuses_a_best_model_of_another_run(tmp_path: Path) -> None:
    from baselines.training import check_best_is_this_runs as _check_best_is_this_runs

    best = tmp_path / "eval" / "best_model.zip"
    best.parent.mkdir()
    best.write_bytes(b"old")
    best.with_suffix(".json").write_text(json.dumps({"num_timesteps": 900}))
    with pytest.raises(ValueError, match="not the best evaluation of this run"):
        _check_best_is_this_runs(best, {"best_eval_timesteps": 256})
    with pytest.raises(ValueError, match="not the best evaluation of this run"):
        _check_best_is_this_runs(best, {"best_eval_timesteps": None})
    _check_best_is_this_runs(best, {"best_eval_timesteps": 900})


def test_output_folders_are_checked_before_the_run_starts(tmp_path: Path) -> None:
    """A models_dir or runs_dir that cannot be a folder is refused, naming it, before any
    file of the run is written (it used to fail at shipping, after training)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    common = {**_tiny_common(tmp_path, "x"), "total_timesteps": 128}
    with pytest.raises(ValueError, match="models_dir '.*a_file'.*not a folder"):
        train(TrainArgs(**common, ship=True, models_dir=str(blocker)), command="pytest")
    with pytest.raises(ValueError, match="models_dir .*not a folder"):
        train(TrainArgs(**common, ship=True, models_dir=str(blocker / "sub")), command="pytest")
    assert not (tmp_path / "runs").exists()
    with pytest.raises(ValueError, match="runs_dir .*not a folder"):
        train(TrainArgs(**{**common, "runs_dir": str(blocker / "runs")}), command="pytest")
    assert blocker.read_text() == "not a folder"
