"""PPO (stable-baselines3) on ``AUVWaypoint-v0``: hyperparameters, environments, callbacks.

The pieces a training run is made of, used by ``scripts/train.py`` and ``auv-gym train``:

- :func:`load_hyperparams` reads one entry of the versioned, rl-baselines3-zoo-style YAML
  file ``baselines/hyperparams/ppo.yml`` (one entry per observation setting).
- :func:`make_train_env` / :func:`make_eval_env` build the native batched environment
  behind :class:`baselines.sb3_vec.NativeVecEnv` with SB3's ``VecMonitor``. Rewards may be
  normalised during training (``VecNormalize(norm_obs=False)``); observations never are,
  so a saved model acts on raw environment observations with ``PPO.load`` alone.
- :func:`make_callbacks`: periodic checkpoints (with the reward-normalisation statistics,
  so that resuming continues them) and an ``EvalCallback`` that evaluates the
  deterministic policy at the environment's *default* control step ``dt`` -- the step the
  benchmark is evaluated at -- whatever ``dt`` the agent trains with.
- :func:`train` runs one training from :class:`TrainArgs`, top to bottom, writing
  everything under ``runs/<run-name>/``; :func:`ship_model` copies a trained model into
  ``baselines/models/`` with a JSON record of the command, seed, steps and wall time.

Why a coarse training step: a 2-unit leg takes ~14 time units, ~700 control steps at the
default ``dt`` = 0.02 (~2800 at 0.005), a long credit-assignment horizon for PPO; at
``dt`` = 0.05 it is ~280. The
learned policy is a smooth MLP feedback ``u(obs)``, so it does not chatter when applied at
a finer step (unlike a tabulated bang-bang law).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import platform
import shlex
import shutil
import subprocess
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from auv_gym.config import AUVConfig, _check_choice, _check_int
from auv_gym.io import write_atomic, write_json_atomic

#: The versioned hyperparameter file (one entry per observation setting).
HYPERPARAMS_PATH = Path(__file__).with_name("hyperparams") / "ppo.yml"
#: Where shipped models live (``ppo_<setting>.zip`` + ``ppo_<setting>.json``).
MODELS_DIR = Path(__file__).with_name("models")
#: Observation settings with an entry in the YAML file and a shipped model.
SETTINGS: tuple[str, ...] = ("paper", "extended")
#: YAML keys that are not ``stable_baselines3.PPO`` keywords.
_NON_PPO_KEYS = ("env_kwargs", "n_envs", "n_timesteps", "normalize_reward")


@dataclass(frozen=True)
class Hyperparams:
    """One YAML entry: environment keywords, batch size in envs, budget, PPO keywords."""

    setting: str
    env_kwargs: dict[str, Any]
    n_envs: int
    n_timesteps: int
    normalize_reward: bool
    ppo_kwargs: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def load_hyperparams(setting: str, path: str | os.PathLike[str] | None = None) -> Hyperparams:
    """The entry ``setting`` of the YAML file ``path`` (default :data:`HYPERPARAMS_PATH`).

    ``env_kwargs`` are validated as :class:`auv_gym.AUVConfig` fields at once, so a typo
    fails here and not an hour into training.
    """
    path = Path(path) if path is not None else HYPERPARAMS_PATH
    with open(path, encoding="utf-8") as fh:
        try:
            data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ValueError(f"{path} is not valid YAML: {exc}") from exc
    if not isinstance(data, dict) or setting not in data:
        allowed = sorted(map(str, data)) if isinstance(data, dict) else []
        raise ValueError(f"setting must be one of {allowed} (entries of {path}); got {setting!r}")
    entry = data[setting]
    if not isinstance(entry, dict) or not isinstance(entry.get("env_kwargs") or {}, dict):
        raise ValueError(f"{path}: entry {setting!r} must be a mapping with a mapping env_kwargs")
    env_kwargs = dict(entry.get("env_kwargs") or {})
    try:
        AUVConfig().replace(**env_kwargs)  # validates names and ranges
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: {setting}.env_kwargs: {exc}") from exc
    n_envs = entry.get("n_envs", 8)
    try:
        n_timesteps = int(float(entry.get("n_timesteps", 1e6)))
    except (TypeError, ValueError, OverflowError):
        raise ValueError(
            f"{path}: {setting}.n_timesteps must be a number; got {entry.get('n_timesteps')!r}"
        ) from None
    _check_int("n_envs", n_envs, 1, 4096)
    _check_int("n_timesteps", n_timesteps, 1)
    ppo_kwargs = {k: v for k, v in entry.items() if k not in _NON_PPO_KEYS}
    for key in ("learning_rate", "clip_range"):
        if key in ppo_kwargs:
            schedule(ppo_kwargs[key], key)
    return Hyperparams(
        setting=setting,
        env_kwargs=env_kwargs,
        n_envs=n_envs,
        n_timesteps=n_timesteps,
        normalize_reward=bool(entry.get("normalize_reward", False)),
        ppo_kwargs=ppo_kwargs,
    )


def make_train_env(
    env_kwargs: Mapping[str, Any],
    n_envs: int,
    seed: int,
    *,
    normalize_reward: bool = False,
    gamma: float = 0.99,
) -> Any:
    """``VecMonitor(NativeVecEnv)``, optionally inside ``VecNormalize(norm_obs=False)``.

    Sub-environment ``i`` is seeded with ``seed + i`` (its own generator, see
    :class:`auv_gym.envs.vector.AUVWaypointVectorEnv`).
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from baselines.sb3_vec import NativeVecEnv

    venv: Any = VecMonitor(NativeVecEnv.make(n_envs, **dict(env_kwargs)))
    venv.seed(seed)
    if normalize_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=gamma)
    return venv


def eval_env_kwargs(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The training keywords with the control step ``dt`` back at the env's default."""
    out = dict(env_kwargs)
    out.pop("dt", None)
    out.pop("n_substeps", None)
    return out


def make_eval_env(env_kwargs: Mapping[str, Any], n_envs: int, seed: int) -> Any:
    """The evaluation env: raw rewards, default ``dt``, wrapped like the training env.

    It is wrapped in a pass-through ``VecNormalize`` (no statistics used) so that SB3's
    ``EvalCallback`` finds the same wrapper types as in a reward-normalised training env.
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from baselines.sb3_vec import NativeVecEnv

    venv: Any = VecMonitor(NativeVecEnv.make(n_envs, **eval_env_kwargs(env_kwargs)))
    venv.seed(seed)
    return VecNormalize(venv, training=False, norm_obs=False, norm_reward=False)


def schedule(value: Any, name: str = "learning_rate") -> Any:
    """A YAML number, or ``"lin_<x>"`` (zoo style): ``x`` decayed linearly to 0 over training.

    The linear schedule is SB3's own ``LinearSchedule`` class, so a saved model unpickles
    with stable-baselines3 alone.
    """
    from stable_baselines3.common.utils import LinearSchedule

    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"{name} must be a number or 'lin_<number>'; got {value!r}")
        try:
            start = float(value.removeprefix("lin_"))
        except ValueError:
            raise ValueError(f"{name} must be a number or 'lin_<number>'; got {value!r}") from None
        return LinearSchedule(start, 0.0, 1.0)
    return value


def make_model(hp: Hyperparams, env: Any, seed: int, *, tensorboard_log: str | None = None) -> Any:
    """A fresh ``stable_baselines3.PPO`` with the entry's keywords, on the CPU."""
    from stable_baselines3 import PPO

    kwargs = dict(hp.ppo_kwargs)
    policy = kwargs.pop("policy", "MlpPolicy")
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = schedule(kwargs[key], key)
    return PPO(
        policy, env, seed=seed, tensorboard_log=tensorboard_log, device="cpu", verbose=0,
        **kwargs,
    )  # fmt: skip


class WallClock:
    """Training wall time across resumes: ``offset`` seconds before plus time since start."""

    def __init__(self, offset: float = 0.0) -> None:
        self.offset = float(offset)
        self.t0 = time.perf_counter()

    def elapsed(self) -> float:
        return self.offset + time.perf_counter() - self.t0


def save_model_atomic(model: Any, path: str | os.PathLike[str]) -> Path:
    """``model.save`` into a temporary file beside ``path``, then ``os.replace`` it there."""
    return write_atomic(path, lambda fh: model.save(fh))


def save_vecnormalize_atomic(venv: Any, path: str | os.PathLike[str]) -> Path:
    """``VecNormalize.save`` (a pickle of the wrapper), written atomically."""
    return write_atomic(path, lambda fh: pickle.dump(venv, fh))


def save_checkpoint(
    model: Any, path: Path, stats_path: Path | None, meta: Mapping[str, Any]
) -> Path:
    """A checkpoint ``path`` (.zip) with its sidecar ``path.with_suffix('.json')`` (``meta``:
    steps, cumulative wall time) and the reward-normalisation statistics at ``stats_path``.

    Every file is written atomically, the sidecar and the statistics first, so a reader
    never finds a checkpoint without them.
    """
    venv = model.get_vec_normalize_env()
    if stats_path is not None and venv is not None:
        save_vecnormalize_atomic(venv, stats_path)
    write_json_atomic(path.with_suffix(".json"), dict(meta))
    return save_model_atomic(model, path)


def _checkpoint_meta(model: Any, clock: WallClock | None) -> dict[str, Any]:
    return {
        "num_timesteps": int(model.num_timesteps),
        "wall_time_s": None if clock is None else round(clock.elapsed(), 3),
    }


def _atomic_checkpoint_callback_class() -> type:
    from stable_baselines3.common.callbacks import CheckpointCallback

    class _AtomicCheckpointCallback(CheckpointCallback):
        def __init__(self, *args: Any, clock: WallClock | None = None, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.clock = clock

        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                stats = self._checkpoint_path("vecnormalize_", extension="pkl")
                save_checkpoint(
                    self.model, Path(self._checkpoint_path(extension="zip")),
                    Path(stats) if self.save_vecnormalize else None,
                    _checkpoint_meta(self.model, self.clock),
                )  # fmt: skip
            return True

    return _AtomicCheckpointCallback


def AtomicCheckpointCallback(*args: Any, clock: WallClock | None = None, **kwargs: Any) -> Any:  # noqa: N802
    """SB3's ``CheckpointCallback`` (same file names) writing every file atomically, with a
    ``ppo_<n>_steps.json`` sidecar: steps and the cumulative wall time at the checkpoint."""
    return _atomic_checkpoint_callback_class()(*args, clock=clock, **kwargs)


def make_callbacks(
    run_dir: Path,
    eval_env: Any,
    *,
    n_envs: int,
    checkpoint_freq: int,
    eval_freq: int,
    n_eval_episodes: int,
    eval_seed: int = 0,
    extra: list[Any] | None = None,
    clock: WallClock | None = None,
    resume_timesteps: int | None = None,
) -> Any:
    """Checkpoints and evaluation under ``run_dir`` (frequencies in total env steps).

    The evaluation reseeds its env with ``eval_seed`` every time (:func:`SeededEvalCallback`),
    so with ``n_eval_episodes`` equal to the eval env's size every evaluation runs the same
    episodes (same missions, headings, currents and noise): successive checkpoints are
    compared with common random numbers and ``best_model.zip`` is picked on a paired basis.
    With ``resume_timesteps`` the evaluation continues the run's ``eval/evaluations.npz``
    (:meth:`resume_from`). Checkpoints, ``best_model.zip`` (with ``best_model.json`` and the
    statistics ``eval/vecnormalize.pkl``) and ``evaluations.npz`` are written atomically.
    """
    from stable_baselines3.common.callbacks import CallbackList

    cbs: list[Any] = []
    if checkpoint_freq > 0:
        cbs.append(
            AtomicCheckpointCallback(
                save_freq=max(checkpoint_freq // n_envs, 1),
                save_path=str(run_dir / "checkpoints"),
                name_prefix="ppo",
                save_vecnormalize=True,
                clock=clock,
            )
        )
    if eval_freq > 0:
        cb = SeededEvalCallback(
            eval_seed,
            eval_env,
            n_eval_episodes=n_eval_episodes,
            eval_freq=max(eval_freq // n_envs, 1),
            log_path=str(run_dir / "eval"),
            best_model_save_path=str(run_dir / "eval"),
            deterministic=True,
            verbose=1,
            clock=clock,
        )
        if resume_timesteps is not None:
            cb.resume_from(resume_timesteps)
        cbs.append(cb)
    cbs.extend(extra or [])
    return CallbackList(cbs)


def _seeded_eval_callback_class() -> type:
    from stable_baselines3.common.callbacks import EvalCallback

    class _SeededEvalCallback(EvalCallback):
        def __init__(
            self, eval_seed: int, *args: Any, clock: WallClock | None = None, **kwargs: Any
        ) -> None:
            best_dir = kwargs.pop("best_model_save_path", None)
            log_dir = kwargs.pop("log_path", None)
            super().__init__(*args, **kwargs)
            self.eval_seed = eval_seed
            self.clock = clock
            self.best_dir = None if best_dir is None else Path(best_dir)
            self.log_dir = None if log_dir is None else Path(log_dir)
            # SB3 writes "<log_path>.npz" in place; it writes a partial name we then rename.
            if self.log_dir is not None:
                self.log_path = str(self.log_dir / ".evaluations.partial")

        @property
        def npz_path(self) -> Path | None:
            return None if self.log_dir is None else self.log_dir / "evaluations.npz"

        def resume_from(self, timesteps: int) -> None:
            """Continue ``evaluations.npz``: keep its evaluations at ``<= timesteps`` (later
            ones belong to the branch being replaced) and the best mean return among them.

            A ``best_model.zip`` whose ``best_model.json`` says it is from after
            ``timesteps`` is renamed ``best_model.replaced_<n>.zip`` (with its JSON and
            statistics), so the best model is always one on the kept curve.
            """
            path = self.npz_path
            if path is None or not path.is_file():
                return
            with np.load(path) as data:
                steps = np.asarray(data["timesteps"])
                keep = steps <= timesteps
                self.evaluations_timesteps = [int(t) for t in steps[keep]]
                self.evaluations_results = [list(r) for r in np.asarray(data["results"])[keep]]
                self.evaluations_length = [
                    [int(x) for x in r] for r in np.asarray(data["ep_lengths"])[keep]
                ]
            if self.evaluations_results:
                means = [float(np.mean(r)) for r in self.evaluations_results]
                self.best_mean_reward = max(means)
                self.last_mean_reward = means[-1]
            meta = None if self.best_dir is None else self.best_dir / "best_model.json"
            if meta is not None and meta.is_file():
                best_steps = int(json.loads(meta.read_text()).get("num_timesteps", -1))
                if best_steps > timesteps:
                    for name in ("best_model.zip", "best_model.json", "vecnormalize.pkl"):
                        old = meta.with_name(name)
                        if old.is_file():
                            stem, dot, ext = name.partition(".")
                            os.replace(
                                old, old.with_name(f"{stem}.replaced_{best_steps}{dot}{ext}")
                            )

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(self.eval_seed)
            before = len(self.evaluations_timesteps)
            best = self.best_mean_reward
            ok = bool(super()._on_step())
            npz = self.npz_path
            if npz is not None and len(self.evaluations_timesteps) > before:
                os.replace(npz.with_name(".evaluations.partial.npz"), npz)
            if self.best_dir is not None and self.best_mean_reward > best:
                meta = {**_checkpoint_meta(self.model, self.clock),
                        "mean_reward": float(self.best_mean_reward)}  # fmt: skip
                save_checkpoint(
                    self.model, self.best_dir / "best_model.zip",
                    self.best_dir / "vecnormalize.pkl", meta,
                )  # fmt: skip
            return ok

    return _SeededEvalCallback


def SeededEvalCallback(  # noqa: N802
    eval_seed: int, *args: Any, clock: WallClock | None = None, **kwargs: Any
) -> Any:
    """SB3's ``EvalCallback`` that reseeds the eval env with ``eval_seed`` before each
    evaluation (common random numbers across evaluations).

    ``evaluations.npz`` is written atomically; ``best_model.zip`` too, with the sidecar
    ``best_model.json`` (steps, cumulative wall time from ``clock``, mean return) and the
    statistics ``vecnormalize.pkl`` beside it (when the model has a ``VecNormalize``).
    """
    return _seeded_eval_callback_class()(eval_seed, *args, clock=clock, **kwargs)


def _help(text: str, **kw: Any) -> Any:
    return field(metadata={"help": text}, **kw)


@dataclass(frozen=True)
class TrainArgs:
    """Arguments of one training run (``scripts/train.py --help`` shows the help texts)."""

    setting: str = _help("observation setting: an entry of the YAML file", default="paper")
    hyperparams: str = _help("hyperparameter YAML file", default=str(HYPERPARAMS_PATH))
    seed: int = _help("seed of PPO and of sub-environment i (seed + i)", default=0)
    total_timesteps: int = _help("env steps to train; 0 = the YAML's n_timesteps", default=0)
    run_name: str = _help("folder under runs_dir; '' = ppo-<setting>-s<seed>", default="")
    runs_dir: str = _help("root folder of the runs", default="runs")
    resume: str = _help("checkpoint .zip to continue from ('' = fresh start)", default="")
    force: bool = _help("clear an existing run folder of the same name first", default=False)
    checkpoint_freq: int = _help("env steps between checkpoints (0 = none)", default=100_000)
    eval_freq: int = _help("env steps between evaluations at the default dt (0 = none)",
                           default=100_000)  # fmt: skip
    n_eval_episodes: int = _help("episodes per evaluation (= eval_envs: one each, CRN)",
                                 default=64)  # fmt: skip
    eval_envs: int = _help("sub-environments of the evaluation env", default=64)
    progress_bar: bool = _help("show SB3's progress bar (tqdm + rich)", default=True)
    tensorboard: bool = _help("write TensorBoard logs to <run>/tb", default=True)
    torch_threads: int = _help("torch intra-op threads (1 is fastest for small MLPs)",
                               default=1)  # fmt: skip
    ship: bool = _help("copy the model to baselines/models/ppo_<setting>.zip",
                       default=False)  # fmt: skip
    ship_best: bool = _help("ship the best evaluated checkpoint instead of the final model",
                            default=False)  # fmt: skip
    models_dir: str = _help("where --ship writes ('' = baselines/models)", default="")

    def __post_init__(self) -> None:
        _check_int("seed", self.seed, 0)
        _check_int("total_timesteps", self.total_timesteps, 0)
        _check_int("checkpoint_freq", self.checkpoint_freq, 0)
        _check_int("eval_freq", self.eval_freq, 0)
        _check_int("n_eval_episodes", self.n_eval_episodes, 1)
        _check_int("eval_envs", self.eval_envs, 1, 4096)
        _check_int("torch_threads", self.torch_threads, 1, 256)
        name = self.name
        if name in (".", "..") or "/" in name or os.sep in name or not name.strip():
            raise ValueError(f"run_name must be a plain folder name (no '/'); got {name!r}")
        if self.ship_best and not self.ship:
            raise ValueError("ship_best needs ship=True (--ship --ship-best)")
        if self.ship_best and self.eval_freq == 0:
            raise ValueError(
                "ship_best needs evaluations of this run (eval_freq > 0); with eval_freq = 0 "
                "ship the final model (--ship alone)"
            )

    @property
    def name(self) -> str:
        return self.run_name or f"ppo-{self.setting}-s{self.seed}"


@dataclass(frozen=True)
class TrainResult:
    """What :func:`train` produced."""

    run_dir: Path
    model_path: Path
    total_timesteps: int
    wall_time: float
    record: dict[str, Any]


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
            cwd=Path(__file__).parent,
        )  # fmt: skip
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def train(args: TrainArgs, command: str | None = None) -> TrainResult:
    """Train PPO as ``args`` says; everything goes to ``<runs_dir>/<run-name>/``.

    Files: ``args.json`` (the arguments and the resolved hyperparameters), ``tb/``
    (TensorBoard), ``checkpoints/ppo_<steps>_steps.zip`` (+ the VecNormalize statistics),
    ``eval/`` (``evaluations.npz``, ``best_model.zip``), ``model.zip`` and ``model.json``
    (the record: command, seed, steps, wall time, versions). Resuming from a checkpoint
    loads its weights, optimiser state, step count and normalisation statistics
    (:func:`vecnormalize_path`; an error if the run normalises rewards and none are found),
    continues ``evaluations.npz`` and the best evaluation so far, and trains up to the same
    total (an error if the checkpoint is already there). The recorded wall time is the
    checkpoint's own cumulative time (its JSON sidecar) plus this run's.
    """
    import stable_baselines3
    import torch

    torch.set_num_threads(args.torch_threads)
    hp = load_hyperparams(args.setting, args.hyperparams)
    total = args.total_timesteps or hp.n_timesteps
    if args.ship_best and args.eval_freq > total:
        raise ValueError(
            f"ship_best needs evaluations of this run: eval_freq ({args.eval_freq}) must be "
            f"<= total_timesteps ({total})"
        )
    if args.ship:
        _check_ship_setting(args.setting, Path(args.models_dir or MODELS_DIR))
    run_dir = Path(args.runs_dir) / args.name
    command = command or command_line()
    resume = Path(args.resume) if args.resume else None
    if resume is not None:
        if not resume.is_file():
            raise ValueError(f"resume must be an existing checkpoint .zip; got {args.resume!r}")
    clear = check_run_dir(run_dir, resume=resume, force=args.force)
    if resume is not None:
        stats = vecnormalize_path(resume)
        if hp.normalize_reward and stats is None:
            raise ValueError(
                f"resume: {resume} has no reward-normalisation statistics beside it "
                f"({_vecnormalize_candidates(resume)[0].name} or vecnormalize.pkl), and "
                f"setting {args.setting!r} normalises rewards"
            )
    gamma = float(hp.ppo_kwargs.get("gamma", 0.99))
    env = make_train_env(
        hp.env_kwargs, hp.n_envs, args.seed, normalize_reward=hp.normalize_reward, gamma=gamma
    )
    eval_seed = args.seed + 1_000_000
    eval_env = make_eval_env(hp.env_kwargs, args.eval_envs, eval_seed)
    tb = str(run_dir / "tb") if args.tensorboard else None
    previous_wall: float | None = 0.0
    if resume is not None:
        if hp.normalize_reward:
            env = load_vecnormalize(vecnormalize_path(resume), env.venv)
        model = load_checkpoint(resume, env, tensorboard_log=tb)
        remaining = total - int(model.num_timesteps)
        if remaining <= 0:
            env.close()
            eval_env.close()
            raise ValueError(
                f"total_timesteps ({total}) must exceed the checkpoint's steps "
                f"({model.num_timesteps}) to resume {resume}: nothing left to train (and "
                f"{run_dir / 'model.zip'} is not overwritten)"
            )
        previous_wall = checkpoint_wall_time(resume)
        print(f"resuming {resume} at {model.num_timesteps} steps; {remaining} to go")
    else:
        model = make_model(hp, env, args.seed, tensorboard_log=tb)
        remaining = total
    if clear:
        clear_run_dir(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_json_atomic(
        run_dir / "args.json",
        {"args": dataclasses.asdict(args), "hyperparams": hp.to_dict(), "command": command},
    )
    clock = WallClock(previous_wall or 0.0)
    callbacks = make_callbacks(
        run_dir, eval_env, n_envs=hp.n_envs, checkpoint_freq=args.checkpoint_freq,
        eval_freq=args.eval_freq, n_eval_episodes=args.n_eval_episodes, eval_seed=eval_seed,
        clock=clock, resume_timesteps=None if resume is None else int(model.num_timesteps),
    )  # fmt: skip
    t0 = time.perf_counter()
    model.learn(
        total_timesteps=remaining, callback=callbacks, progress_bar=args.progress_bar,
        reset_num_timesteps=resume is None, tb_log_name="ppo",
    )  # fmt: skip
    wall = time.perf_counter() - t0
    model_path = run_dir / "model.zip"
    meta = _checkpoint_meta(model, clock)
    record = {
        "setting": args.setting,
        "command": command,
        "seed": args.seed,
        "total_timesteps": int(model.num_timesteps),
        "wall_time_s": round(meta["wall_time_s"], 1) if previous_wall is not None else None,
        "wall_time_this_run_s": round(wall, 1),
        "resumed_from": args.resume or None,
        "train_dt": hp.env_kwargs.get("dt", AUVConfig().dt),
        "env_kwargs": hp.env_kwargs,
        "eval_env_kwargs": eval_env_kwargs(hp.env_kwargs),
        "hyperparams": hp.to_dict(),
        "torch_threads": args.torch_threads,
        "machine": f"{platform.machine()} {platform.system()}, {os.cpu_count()} CPUs",
        "versions": {
            "python": platform.python_version(),
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "numpy": np.__version__,
        },
        "git_commit": _git_commit(),
        **_eval_record(run_dir),
    }
    # The record and the statistics first, the model last: never a model.zip without them.
    save_checkpoint(model, model_path, run_dir / "vecnormalize.pkl", {**meta, **record})
    env.close()
    eval_env.close()
    if args.ship:
        best = run_dir / "eval" / "best_model.zip"
        if args.ship_best:
            _check_best_is_this_runs(best, record)
            best_wall = checkpoint_wall_time(best)
            shipped = {**record, "shipped": "eval/best_model.zip",
                       "total_timesteps": record["best_eval_timesteps"],
                       "wall_time_s": None if best_wall is None else round(best_wall, 1)}  # fmt: skip
            ship_model(best, args.setting, shipped, args.models_dir or None)
        else:
            ship_model(model_path, args.setting, {**record, "shipped": "model.zip"},
                       args.models_dir or None)  # fmt: skip
    return TrainResult(run_dir, model_path, int(model.num_timesteps), wall, record)


def command_line(argv: list[str] | None = None) -> str:
    """The command that started this process, in a portable form (no interpreter path):
    ``auv-gym ...``, ``python -m baselines.<module> ...`` or ``python <script> ...`` (the
    script relative to the working directory when it lies below it)."""
    argv = list(sys.argv if argv is None else argv)
    prog = Path(argv[0]) if argv and argv[0] else Path("python")
    if prog.suffix != ".py":
        head = [prog.name]
    elif prog.resolve().parent == Path(__file__).resolve().parent:
        head = ["python", "-m", f"baselines.{prog.stem}"]
    else:
        try:
            head = ["python", str(prog.resolve().relative_to(Path.cwd().resolve()))]
        except ValueError:
            head = ["python", prog.name]
    return shlex.join([*head, *argv[1:]])


def check_run_dir(run_dir: Path, *, resume: Path | None, force: bool) -> bool:
    """Make sure a run never mixes with another run's files in ``run_dir``; ``True`` if
    the folder must be cleared (:func:`clear_run_dir`) before training.

    A missing or empty folder is fine. A folder holding files is accepted only to resume
    one of its own checkpoints (``resume`` inside it), or with ``force``: its contents are
    then deleted (only in a folder that looks like a run: it has ``args.json``).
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


def load_vecnormalize(path: str | os.PathLike[str] | None, venv: Any) -> Any:
    """``VecNormalize.load(path, venv)``; a damaged file is a ``ValueError`` naming it."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        return VecNormalize.load(str(path), venv)
    except Exception as exc:  # unpickling a damaged file can raise almost anything
        raise ValueError(f"{path} is not readable VecNormalize statistics: {exc!r}") from exc


def load_checkpoint(path: str | os.PathLike[str], env: Any, **kwargs: Any) -> Any:
    """``PPO.load(path, env)`` on the CPU; a damaged or mismatching file is a ``ValueError``."""
    from stable_baselines3 import PPO

    try:
        return PPO.load(str(path), env=env, device="cpu", **kwargs)
    except Exception as exc:  # a damaged zip or pickle can raise almost anything
        raise ValueError(f"{path} is not a loadable PPO checkpoint: {exc!r}") from exc


def _check_best_is_this_runs(best: Path, record: Mapping[str, Any]) -> None:
    """Refuse to ship a ``best_model.zip`` that is not the best of this run's evaluations."""
    meta = best.with_suffix(".json")
    steps = record.get("best_eval_timesteps")
    found = json.loads(meta.read_text(encoding="utf-8")).get("num_timesteps") if (
        best.is_file() and meta.is_file()) else None  # fmt: skip
    if steps is None or found != steps:
        raise ValueError(
            f"ship_best: {best} is not the best evaluation of this run (evaluations best at "
            f"{steps} steps, the file is from {found}); nothing shipped, the final model is "
            f"{best.parent.parent / 'model.zip'}"
        )


def _vecnormalize_candidates(checkpoint: Path) -> list[Path]:
    out = []
    if checkpoint.stem.startswith("ppo_") and checkpoint.stem.endswith("_steps"):
        steps = checkpoint.stem.removeprefix("ppo_").removesuffix("_steps")
        out.append(checkpoint.with_name(f"ppo_vecnormalize_{steps}_steps.pkl"))
    out.append(checkpoint.with_name("vecnormalize.pkl"))
    return out


def vecnormalize_path(checkpoint: str | os.PathLike[str]) -> Path | None:
    """The reward-normalisation statistics saved with ``checkpoint``, ``None`` if none.

    ``checkpoints/ppo_<n>_steps.zip`` -> ``checkpoints/ppo_vecnormalize_<n>_steps.pkl``
    (SB3's ``CheckpointCallback`` names); ``model.zip`` and ``eval/best_model.zip`` ->
    ``vecnormalize.pkl`` beside them.
    """
    for p in _vecnormalize_candidates(Path(checkpoint)):
        if p.is_file():
            return p
    return None


def checkpoint_wall_time(checkpoint: str | os.PathLike[str]) -> float | None:
    """Cumulative training wall time at ``checkpoint`` from its JSON sidecar
    (``<name>.json``: ``wall_time_s``), ``None`` if there is none."""
    meta = Path(checkpoint).with_suffix(".json")
    if not meta.is_file():
        return None
    value = json.loads(meta.read_text(encoding="utf-8")).get("wall_time_s")
    return None if value is None else float(value)


def _eval_record(run_dir: Path) -> dict[str, Any]:
    """The last and the best evaluation (mean return at the default dt) and their steps."""
    path = run_dir / "eval" / "evaluations.npz"
    if not path.is_file():
        return {"last_eval_mean_return": None, "best_eval_mean_return": None,
                "best_eval_timesteps": None}  # fmt: skip
    with np.load(path) as data:
        means = data["results"].mean(axis=1)
        steps = data["timesteps"]
    best = int(np.argmax(means))
    return {
        "last_eval_mean_return": float(means[-1]),
        "best_eval_mean_return": float(means[best]),
        "best_eval_timesteps": int(steps[best]),
        "eval_curve": [[int(t), round(float(m), 4)] for t, m in zip(steps, means, strict=True)],
    }


def ship_model(
    model_path: str | os.PathLike[str],
    setting: str,
    record: Mapping[str, Any],
    models_dir: str | os.PathLike[str] | None = None,
) -> Path:
    """Copy ``model_path`` to ``<models_dir>/ppo_<setting>.zip`` with its JSON record.

    ``setting`` must be one of :data:`SETTINGS` in the shipped folder (the default
    :data:`MODELS_DIR`); any plain name elsewhere. Both files are written atomically (unique temporary names, removed on failure), the
    JSON first: a reader never finds a new zip beside an old record or no record.
    """
    folder = Path(models_dir) if models_dir is not None else MODELS_DIR
    _check_ship_setting(setting, folder)
    dest = folder / f"ppo_{setting}.zip"
    data = Path(model_path).read_bytes()
    write_json_atomic(dest.with_suffix(".json"), dict(record))
    write_atomic(dest, lambda fh: fh.write(data))
    return dest


def _check_ship_setting(setting: str, folder: Path) -> None:
    if folder.resolve() == MODELS_DIR.resolve():
        _check_choice("setting", setting, SETTINGS)
    elif not setting or "/" in setting or os.sep in setting:
        raise ValueError(f"setting must be a plain name to ship; got {setting!r}")


def shipped_model_path(setting: str, models_dir: str | os.PathLike[str] | None = None) -> Path:
    """``baselines/models/ppo_<setting>.zip``."""
    _check_choice("setting", setting, SETTINGS)
    return (Path(models_dir) if models_dir is not None else MODELS_DIR) / f"ppo_{setting}.zip"


def load_shipped_model(setting: str, models_dir: str | os.PathLike[str] | None = None) -> Any:
    """``PPO.load`` of a shipped model on the CPU (raises ``FileNotFoundError`` if absent)."""
    from stable_baselines3 import PPO

    path = shipped_model_path(setting, models_dir)
    if not path.is_file():
        raise FileNotFoundError(f"no shipped model at {path}; train one with auv-gym train")
    return PPO.load(str(path), device="cpu")


def args_parser(cls: type | None = None, description: str = "train PPO on AUVWaypoint-v0") -> Any:
    """The training argument parser (the same as ``auv-gym train``'s), for ``TrainArgs``."""
    from baselines.cli import ArgumentParser, add_train_arguments

    if cls is not None and cls is not TrainArgs:
        raise TypeError(f"args_parser builds the parser of TrainArgs; got {cls!r}")
    parser = ArgumentParser(description=description)
    add_train_arguments(parser)
    return parser


__all__ = [
    "HYPERPARAMS_PATH",
    "MODELS_DIR",
    "SETTINGS",
    "Hyperparams",
    "TrainArgs",
    "TrainResult",
    "WallClock",
    "AtomicCheckpointCallback",
    "check_run_dir",
    "checkpoint_wall_time",
    "clear_run_dir",
    "command_line",
    "load_checkpoint",
    "load_vecnormalize",
    "save_checkpoint",
    "save_model_atomic",
    "save_vecnormalize_atomic",
    "vecnormalize_path",
    "args_parser",
    "eval_env_kwargs",
    "load_hyperparams",
    "SeededEvalCallback",
    "load_shipped_model",
    "make_callbacks",
    "make_eval_env",
    "make_model",
    "make_train_env",
    "schedule",
    "ship_model",
    "shipped_model_path",
    "train",
]
