"""A training sweep resumes after SIGKILL or Ctrl-C: an interrupted run continues from its
newest checkpoint, or restarts from a clean folder (the stale one moved aside); a
completed run is returned as it is, never retrained or deleted; another run's folder is
left alone.

Each sweep is a subprocess (``python -m baselines.cli sweep``) training tiny PPO runs (2 envs
x 32 steps a rollout, a 16-unit net, 50 rollouts); the rerun has a wall-clock limit, so a
regression fails instead of hanging.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from test_sweep_hardening import (
    alive,
    children,
    default_sigint,
    env,
    wait_or_explain,
    wait_until,
)

from baselines.sweep import FAILURES, load_result
from baselines.training.resume import INTERRUPTED_DIR

TRAIN = "baselines.sweep.tasks:train_run"
TOTAL = 50 * 64  # 50 rollouts of 2 envs x 32 steps
TINY = {"tiny": {"env_kwargs": {"random_mission_waypoints": 2, "v_r": 0.6, "dt": 0.05,
                                "max_time": 5.0},
                 "n_envs": 2, "n_timesteps": TOTAL, "normalize_reward": True,
                 "policy": "MlpPolicy", "n_steps": 32, "batch_size": 32, "n_epochs": 1,
                 "policy_kwargs": {"net_arch": [16]}}}  # fmt: skip
RUN = "ppo-tiny-s1"


def write_spec(tmp_path: Path, checkpoint_freq: int) -> Path:
    hp = tmp_path / "ppo_tiny.yml"
    hp.write_text(yaml.safe_dump(TINY))
    kwargs = {"preset": "tiny", "seed": 1, "hyperparams": str(hp), "total_timesteps": TOTAL,
              "runs_dir": str(tmp_path / "runs"), "checkpoint_freq": checkpoint_freq,
              "eval_freq": 0, "tensorboard": False}  # fmt: skip
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"tasks": [{"key": RUN, "fn": TRAIN, "kwargs": kwargs}]}))
    return spec


def sweep_argv(tmp_path: Path, spec: Path) -> list[str]:
    return [sys.executable, "-m", "baselines.cli", "sweep", str(tmp_path / "out"), "--spec", str(spec),
            "--backend", "process", "--workers", "1", "--retries", "0", "--quiet"]  # fmt: skip


def interrupt(tmp_path: Path, spec: Path, ready: Any, signum: int) -> None:
    """Start the sweep, wait for ``ready()``, send ``signum`` to the driver, and wait until
    the driver and its worker are gone."""
    proc = subprocess.Popen(sweep_argv(tmp_path, spec), cwd=tmp_path, env=env(),
                            start_new_session=True, preexec_fn=default_sigint,
                            stdout=subprocess.DEVNULL,
                            stderr=(tmp_path / "driver.err").open("wb"))  # fmt: skip
    workers: list[int] = []
    try:
        assert wait_until(ready, 300), "the run never got going"
        workers = children(proc.pid)
        os.kill(proc.pid, signum)
        wait_or_explain(proc, 120, tmp_path / "driver.err")
        assert wait_until(lambda: not any(map(alive, workers)), 10), "a worker lived on"
    finally:
        for p in [proc.pid, *workers]:
            if alive(p):
                os.kill(p, signal.SIGKILL)


def rerun(tmp_path: Path, spec: Path) -> dict[str, Any]:
    res = subprocess.run(sweep_argv(tmp_path, spec), cwd=tmp_path, env=env(),
                         capture_output=True, text=True, timeout=400)  # fmt: skip
    failures = tmp_path / "out" / FAILURES
    assert res.returncode == 0, failures.read_text() if failures.exists() else res.stderr
    record: dict[str, Any] = load_result(tmp_path / "out", RUN)
    return record


def steps(path: Path) -> int:
    return int(path.stem.split("_")[1])


def test_a_sigkilled_training_sweep_resumes_from_the_newest_checkpoint(tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    spec = write_spec(tmp_path, checkpoint_freq=64)
    run = tmp_path / "runs" / RUN
    ckpts = run / "checkpoints"
    interrupt(tmp_path, spec, lambda: list(ckpts.glob("ppo_*_steps.zip")), signal.SIGKILL)
    assert not (run / "model.json").exists(), "the kill must land midway"
    newest = max(steps(p) for p in ckpts.glob("ppo_*_steps.zip"))
    assert newest < TOTAL and (run / "args.json").is_file()

    record = rerun(tmp_path, spec)  # the old code: "run folder already holds a run"
    resumed = Path(record["resumed_from"])
    assert resumed.parent == ckpts and steps(resumed) == newest
    assert record["total_timesteps"] == TOTAL
    model = PPO.load(str(run / "model.zip"), device="cpu")
    assert model.num_timesteps == TOTAL

    # Completed, but its result never reached the driver: kept as it is, not retrained.
    stamp = (run / "model.zip").stat()
    (tmp_path / "out" / f"{RUN}.json").unlink()
    again = rerun(tmp_path, spec)
    after = (run / "model.zip").stat()
    assert (after.st_ino, after.st_mtime_ns) == (stamp.st_ino, stamp.st_mtime_ns)
    assert again["resumed_from"] == record["resumed_from"]
    assert again["total_timesteps"] == TOTAL and again["model_path"] == str(run / "model.zip")


def test_a_run_interrupted_before_its_first_checkpoint_restarts_clean(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT to the driver) while the run trains, with no checkpoints: the rerun
    moves the stale folder aside and trains from scratch."""
    for attempt in range(3):  # the run is short: on a loaded host it may finish first
        root = tmp_path / f"try{attempt}"
        root.mkdir()
        spec = write_spec(root, checkpoint_freq=0)
        run = root / "runs" / RUN
        started = (run / "args.json").is_file
        interrupt(root, spec, started, signal.SIGINT)
        if not (run / "model.json").exists():
            break
    else:
        pytest.fail("the run finished before the interrupt in 3 tries; it never landed midway")
    record = rerun(root, spec)
    assert record["resumed_from"] is None and record["total_timesteps"] == TOTAL
    (aside,) = (root / "runs" / INTERRUPTED_DIR).iterdir()
    assert aside.name.startswith(f"{RUN}.") and (aside / "args.json").is_file()
    assert not (aside / "model.zip").exists() and (run / "model.zip").is_file()


def test_another_runs_folder_is_left_alone(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, checkpoint_freq=0)
    run = tmp_path / "runs" / RUN
    run.mkdir(parents=True)
    other = {"args": {"preset": "tiny", "seed": 99}, "note": "someone else's run"}
    (run / "args.json").write_text(json.dumps(other))
    (run / "keep.txt").write_text("mine")
    res = subprocess.run(sweep_argv(tmp_path, spec), cwd=tmp_path, env=env(),
                         capture_output=True, text=True, timeout=400)  # fmt: skip
    assert res.returncode == 1
    (failure,) = json.loads((tmp_path / "out" / FAILURES).read_text())
    assert "already holds a run" in failure["error"]
    assert sorted(p.name for p in run.iterdir()) == ["args.json", "keep.txt"]
    assert json.loads((run / "args.json").read_text()) == other
    assert not (tmp_path / "runs" / INTERRUPTED_DIR).exists()


@pytest.mark.parametrize("field", ["seed", "total_timesteps"])
def test_is_this_run_compares_every_field(tmp_path: Path, field: str) -> None:
    import dataclasses

    from baselines.training.args import TrainArgs
    from baselines.training.resume import is_this_run

    args = TrainArgs(preset="tiny", seed=1, total_timesteps=64, runs_dir=str(tmp_path))
    run = tmp_path / args.name
    run.mkdir()
    recorded = dataclasses.asdict(dataclasses.replace(args, resume="x.zip", force=True))
    (run / "args.json").write_text(json.dumps({"args": recorded}))
    assert is_this_run(run, args)  # resume and force aside
    (run / "args.json").write_text(json.dumps({"args": {**recorded, field: 2}}))
    assert not is_this_run(run, args)


def test_an_args_json_from_before_the_preset_rename_is_refused_naming_the_key(
    tmp_path: Path,
) -> None:
    import dataclasses

    from baselines.training.args import TrainArgs
    from baselines.training.resume import is_this_run, rerun_args

    args = TrainArgs(preset="tiny", seed=1, total_timesteps=64, runs_dir=str(tmp_path))
    run = tmp_path / args.name
    run.mkdir()
    recorded = dataclasses.asdict(args)
    old = {("setting" if k == "preset" else k): v for k, v in recorded.items()}
    (run / "args.json").write_text(json.dumps({"args": old}))
    for call in (lambda: is_this_run(run, args), lambda: rerun_args(args)):
        with pytest.raises(ValueError, match=r"'args\.setting' was renamed 'preset'") as err:
            call()
        assert "\n" not in str(err.value) and "args.json" in str(err.value)
    assert sorted(p.name for p in run.iterdir()) == ["args.json"]  # nothing moved or deleted
