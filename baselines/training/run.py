"""One training run, top to bottom (CleanRL style): :func:`train`.

Everything goes to ``<runs_dir>/<run-name>/``: ``args.json`` (the arguments and the
resolved hyperparameters), ``tb/`` (TensorBoard), ``checkpoints/<algo>_<steps>_steps.zip``
(+ statistics, sidecar and, off-policy, the replay buffer), ``eval/`` (``evaluations.npz``, ``best_model.zip``),
``model.zip`` and ``model.json`` (the record: command, seed, steps, wall time, versions).
A run folder never mixes two runs (:func:`check_run_dir`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import platform
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import stable_baselines3
import torch

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from auv_gym.config import AUVConfig
from auv_gym.files import exclusive_lock, set_aside
from auv_gym.io import write_json_atomic
from baselines.training.args import TrainArgs, TrainResult
from baselines.training.artifacts import (
    MODELS_DIR,
    WallClock,
    check_ship_preset,
    checkpoint_meta,
    checkpoint_steps,
    checkpoint_wall_time,
    eval_record,
    load_checkpoint,
    load_vecnormalize,
    replay_buffer_path,
    save_checkpoint,
    ship_run,
    vecnormalize_candidates,
    vecnormalize_path,
)
from baselines.training.callbacks import make_callbacks
from baselines.training.envs import eval_env_kwargs, make_eval_env, make_train_env
from baselines.training.hyperparams import Hyperparams, load_hyperparams, make_model

#: The evaluation env's seed is the run's seed plus this (disjoint from the training envs').
EVAL_SEED_OFFSET = 1_000_000


def train(args: TrainArgs, command: str | None = None) -> TrainResult:
    """Train ``args.algo`` (PPO, SAC or TD3) as ``args`` says; everything goes to
    ``<runs_dir>/<run-name>/``.

    Resuming from a checkpoint loads its weights, optimiser state, step count and
    normalisation statistics (an error if the run normalises rewards and none are found),
    off-policy its replay buffer when the checkpoint has one (else it refills from empty),
    continues ``evaluations.npz`` and the best evaluation so far, and trains up to the same
    total (an error if the checkpoint is already there). The recorded wall time is the
    checkpoint's own cumulative time (its JSON sidecar) plus this run's.
    """
    # 1. Every check before any work: hyperparameters, the run folder, what to resume.
    torch.set_num_threads(args.torch_threads)
    hp = load_hyperparams(args.preset, args.hyperparams_file, algo=args.algo)
    total = args.total_timesteps or hp.n_timesteps
    run_dir = Path(args.runs_dir) / args.name
    resume = _check_inputs(args, hp, total)
    check_run_dir(run_dir, resume=resume, force=args.force)  # early; again under the lock
    command = command or command_line()

    # 2. Environments: training at the entry's dt, evaluation at the env's default dt.
    eval_seed = args.seed + EVAL_SEED_OFFSET
    env, eval_env = _make_envs(args, hp, eval_seed)
    with contextlib.ExitStack() as stack:
        stack.callback(eval_env.close)
        stack.callback(env.close)
        # 3. The model: fresh, or the checkpoint's (and its statistics and wall time).
        tb = str(run_dir / "tb") if args.tensorboard else None
        previous_wall: float | None
        if resume is None:
            model, previous_wall = make_model(hp, env, args.seed, tensorboard_log=tb), 0.0
        else:
            model, previous_wall = _resume(resume, hp, env, tb, total, run_dir, args.algo)
        remaining = total - (0 if resume is None else int(model.num_timesteps))

        # 4. The run folder (claimed: one run at a time; with force the old run is set aside
        # and deleted only once the new one is saved), then training.
        stack.enter_context(exclusive_lock(run_dir, wait=False))
        if check_run_dir(run_dir, resume=resume, force=args.force):
            stack.enter_context(set_aside(run_dir, lambda name: True))
        run_dir.mkdir(parents=True, exist_ok=True)
        write_json_atomic(run_dir / "args.json", {"args": dataclasses.asdict(args),
                          "hyperparams_file": args.hyperparams_file,
                          "hyperparams": hp.to_dict(), "command": command})  # fmt: skip
        clock = WallClock(previous_wall or 0.0)
        callbacks = make_callbacks(
            run_dir, eval_env, n_envs=hp.n_envs, checkpoint_freq=args.checkpoint_freq,
            eval_freq=args.eval_freq, n_eval_episodes=args.n_eval_episodes, eval_seed=eval_seed,
            clock=clock, resume_timesteps=None if resume is None else int(model.num_timesteps),
            algo=args.algo,
        )  # fmt: skip
        t0 = time.perf_counter()
        model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=args.progress_bar,
                    reset_num_timesteps=resume is None, tb_log_name=args.algo)  # fmt: skip
        wall = time.perf_counter() - t0

        # 5. The final model with its record (record and statistics first), then shipping.
        meta = checkpoint_meta(model, clock)
        record = run_record(args, hp, model, command, run_dir,
                            wall_time=meta["wall_time_s"] if previous_wall is not None else None,
                            wall_time_this_run=wall)  # fmt: skip
        model_path = run_dir / "model.zip"
        save_checkpoint(model, model_path, run_dir / "vecnormalize.pkl", {**meta, **record})
    if args.ship:
        ship_run(run_dir, args.preset, record, best=args.ship_best, models_dir=args.models_dir,
                 algo=args.algo)  # fmt: skip
    return TrainResult(run_dir, model_path, int(model.num_timesteps), wall, record)


def _make_envs(args: TrainArgs, hp: Hyperparams, eval_seed: int) -> tuple[Any, Any]:
    """The training env (the entry's dt, shaping, reward normalisation) and the evaluation
    env (the env's default dt, unshaped)."""
    env = make_train_env(hp.env_kwargs, hp.n_envs, args.seed,
                         normalize_reward=hp.normalize_reward, gamma=hp.gamma,
                         env_id=hp.env_id, shaping=hp.shaping, pool=hp.pool)  # fmt: skip
    eval_env = make_eval_env(hp.env_kwargs, args.eval_envs, eval_seed,
                             wrap_normalize=hp.normalize_reward, env_id=hp.env_id,
                             shaped=bool(hp.shaping) or hp.oracle_shaped,
                             background=bool((hp.shaping or {}).get("background")))  # fmt: skip
    return env, eval_env


def _check_inputs(args: TrainArgs, hp: Hyperparams, total: int) -> Path | None:
    """The checks that need the hyperparameters; the checkpoint to resume (or ``None``)."""
    if args.ship_best and args.eval_freq > total:
        raise ValueError(
            f"ship_best needs evaluations of this run: eval_freq ({args.eval_freq}) must be "
            f"<= total_timesteps ({total})"
        )
    check_out_folder(Path(args.runs_dir), "runs_dir")
    if args.ship:
        check_ship_preset(args.preset, Path(args.models_dir or MODELS_DIR))
        check_out_folder(Path(args.models_dir or MODELS_DIR), "models_dir")
    if not args.resume:
        return None
    resume = Path(args.resume)
    if not resume.is_file():
        raise ValueError(f"resume must be an existing checkpoint .zip; got {args.resume!r}")
    named = checkpoint_steps(resume)
    if named is not None and named[0] != args.algo:
        raise ValueError(
            f"resume: {resume.name} is a {named[0]} checkpoint and algo is {args.algo!r}; "
            f"pass --algo {named[0]}"
        )
    if hp.normalize_reward and vecnormalize_path(resume) is None:
        raise ValueError(
            f"resume: {resume} has no reward-normalisation statistics beside it "
            f"({vecnormalize_candidates(resume)[0].name} or vecnormalize.pkl), and "
            f"preset {args.preset!r} normalises rewards"
        )
    return resume


def _resume(
    resume: Path,
    hp: Hyperparams,
    env: Any,
    tb: str | None,
    total: int,
    run_dir: Path,
    algo: str = "ppo",
) -> tuple[Any, float | None]:
    """The checkpoint's model on ``env`` (with its statistics and, off-policy, its replay
    buffer) and its wall time."""
    if hp.normalize_reward:
        env = load_vecnormalize(vecnormalize_path(resume), env.venv)
    model = load_checkpoint(resume, env, algo, tensorboard_log=tb)
    remaining = total - int(model.num_timesteps)
    if remaining <= 0:
        raise ValueError(
            f"total_timesteps ({total}) must exceed the checkpoint's steps "
            f"({model.num_timesteps}) to resume {resume}: nothing left to train (and "
            f"{run_dir / 'model.zip'} is not overwritten)"
        )
    buffer = replay_buffer_path(resume) if algo != "ppo" else None
    if buffer is not None:
        try:
            model.load_replay_buffer(str(buffer))
        except Exception as exc:  # a damaged pickle can raise almost anything
            raise ValueError(f"{buffer} is not a loadable replay buffer: {exc!r}") from exc
    elif algo != "ppo":
        print(f"resume: no replay buffer beside {resume}; the {algo} buffer starts empty")
    print(f"resuming {resume} at {model.num_timesteps} steps; {remaining} to go")
    return model, checkpoint_wall_time(resume)


def check_out_folder(folder: Path, field: str) -> None:
    """``folder`` is an existing folder, or one that can be created: its nearest existing
    ancestor is a writable folder (checked before a run starts, so that nothing is written
    for a run that cannot finish)."""
    base = folder.absolute()
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise ValueError(f"{field} {str(folder)!r}: {base} exists and is not a folder")
    if not os.access(base, os.W_OK):
        raise ValueError(f"{field} {str(folder)!r}: {base} is not writable")


def check_run_dir(run_dir: Path, *, resume: Path | None, force: bool) -> bool:
    """Make sure a run never mixes with another run's files in ``run_dir``; ``True`` if
    the folder's old run must be replaced: :func:`train` sets it aside
    (:func:`auv_gym.files.set_aside`) and deletes it only once the new run is saved (a failed
    or interrupted run puts it back).

    A missing or empty folder is fine. A folder holding files is accepted only to resume
    one of its own checkpoints (``resume`` inside it), or with ``force``: its contents are
    then replaced (only in a folder that looks like a run: it has ``args.json``).
    """
    if not run_dir.exists() or (run_dir.is_dir() and not any(run_dir.iterdir())):
        return False
    if not run_dir.is_dir():
        raise ValueError(f"run folder {run_dir} exists and is not a folder")
    inside = resume is not None and resume.resolve().is_relative_to(run_dir.resolve())
    if inside and force:
        raise ValueError(f"force would delete {resume}, the checkpoint to resume")
    if inside:
        return False
    if not force:
        what = "another run's files" if resume is not None else "a run"
        raise FileExistsError(
            f"run folder {run_dir} already holds {what}; resume one of its checkpoints "
            f"(--resume), pick another --run-name, or pass --force to delete it first"
        )
    if not (run_dir / "args.json").is_file():
        raise ValueError(
            f"force: {run_dir} does not look like a training run (no args.json); not deleted"
        )
    return True


def clear_run_dir(run_dir: Path) -> None:
    """Delete the contents of ``run_dir`` (checkpoints, evaluations, models, logs)."""
    for child in run_dir.iterdir():
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def run_record(
    args: TrainArgs,
    hp: Hyperparams,
    model: Any,
    command: str,
    run_dir: Path,
    *,
    wall_time: float | None,
    wall_time_this_run: float,
) -> dict[str, Any]:
    """``model.json``: how the model was made (command, seed, steps, wall time, versions,
    machine, commit and whether the tree had uncommitted changes) and its evaluations (:func:`~baselines.training.artifacts.eval_record`)."""
    return {
        "algo": args.algo,
        "preset": args.preset,
        "command": command,
        "seed": args.seed,
        "total_timesteps": int(model.num_timesteps),
        "wall_time_s": None if wall_time is None else round(wall_time, 1),
        "wall_time_this_run_s": round(wall_time_this_run, 1),
        "resumed_from": args.resume or None,
        "train_dt": hp.env_kwargs.get("dt", AUVConfig().dt),
        "env_kwargs": hp.env_kwargs,
        "eval_env_kwargs": eval_env_kwargs(hp.env_kwargs),
        "hyperparams_file": args.hyperparams_file,
        "hyperparams": hp.to_dict(),
        "torch_threads": args.torch_threads,
        "machine": f"{platform.machine()} {platform.system()}, {os.cpu_count()} CPUs",
        "versions": {
            "python": platform.python_version(),
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "numpy": np.__version__,
        },
        "git_commit": git_commit(),
        "git_dirty": git_dirty(),
        **eval_record(run_dir),
    }


def git_commit(where: Path | None = None) -> str:
    """The commit (``HEAD``) of the git checkout holding ``where`` (default: this source
    tree); ``""`` outside a checkout. Whether the tree differs from it: :func:`git_dirty`."""
    out = _git(["rev-parse", "HEAD"], where)
    return "" if out is None else out.strip()


def git_dirty(where: Path | None = None) -> bool | None:
    """Whether the checkout holding ``where`` (default: this source tree) has uncommitted
    changes to tracked files, staged or not, so that :func:`git_commit` does not name the
    code that ran; ``None`` outside a checkout. Untracked files do not count (run folders
    and caches are untracked; new code only runs once a tracked file imports it)."""
    out = _git(["status", "--porcelain", "--untracked-files=no"], where)
    return None if out is None else bool(out.strip())


def _git(args: list[str], where: Path | None) -> str | None:
    """``git args``'s stdout in ``where``, or ``None`` when git fails (no checkout, no git)."""
    try:
        out = subprocess.run(
            ["git", *args], capture_output=True, text=True, timeout=5,
            cwd=Path(__file__).parent if where is None else where,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout if out.returncode == 0 else None


def command_line(argv: list[str] | None = None) -> str:
    """The command that started this process, in a portable form (no interpreter path):
    ``auv-gym ...``, ``python -m baselines.<module> ...`` or ``python <script> ...`` (the
    script relative to the working directory when it lies below it)."""
    argv = list(sys.argv if argv is None else argv)
    prog = Path(argv[0]) if argv and argv[0] else Path("python")
    package = Path(__file__).resolve().parent.parent
    if prog.suffix != ".py":
        head = [prog.name]
    elif prog.resolve().parent == package:
        head = ["python", "-m", f"baselines.{prog.stem}"]
    elif prog.name == "__main__.py" and prog.resolve().parent.parent == package:
        head = ["python", "-m", f"baselines.{prog.resolve().parent.name}"]
    else:
        try:
            head = ["python", str(prog.resolve().relative_to(Path.cwd().resolve()))]
        except ValueError:
            head = ["python", prog.name]
    return shlex.join([*head, *argv[1:]])


__all__ = ["EVAL_SEED_OFFSET", "check_run_dir", "clear_run_dir", "command_line", "git_commit",
           "git_dirty", "run_record", "train"]  # fmt: skip
