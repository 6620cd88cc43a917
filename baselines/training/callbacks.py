"""Training callbacks: atomic checkpoints and a seeded (common random numbers) evaluation.

Both are plain subclasses of SB3's callbacks. Frequencies given to :func:`make_callbacks`
are in total env steps (SB3 counts calls, one per batched step of ``n_envs`` envs).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CallbackList,
    CheckpointCallback,
    EvalCallback,
)

from auv_gym.files import open_regular, read_text
from baselines.training.artifacts import (
    WallClock,
    checkpoint_meta,
    save_checkpoint,
    save_replay_buffer_atomic,
)

#: Sub-folder of the evaluation folder where SB3 writes ``evaluations.npz`` before it is
#: moved into place (SB3 writes it in place with ``np.savez``, not atomically).
STAGING = ".staging"


class AtomicCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` (same file names) writing every file atomically, with a
    ``<prefix>_<n>_steps.json`` sidecar: steps and the cumulative wall time from ``clock``.

    With ``save_replay_buffer`` (off-policy models) ``<prefix>_replay_buffer_<n>_steps.pkl``
    is written before the model, like the sidecar and the statistics.
    """

    def __init__(self, *args: Any, clock: WallClock | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.clock = clock

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            folder, n = Path(self.save_path), self.num_timesteps
            stats = folder / f"{self.name_prefix}_vecnormalize_{n}_steps.pkl"
            if self.save_replay_buffer and getattr(self.model, "replay_buffer", None) is not None:
                buffer = folder / f"{self.name_prefix}_replay_buffer_{n}_steps.pkl"
                save_replay_buffer_atomic(self.model, buffer)
            save_checkpoint(
                self.model, folder / f"{self.name_prefix}_{n}_steps.zip",
                stats if self.save_vecnormalize else None, checkpoint_meta(self.model, self.clock),
            )  # fmt: skip
        return True


class SeededEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` that reseeds the eval env with ``eval_seed`` before each
    evaluation (common random numbers across evaluations).

    ``<log_path>/evaluations.npz`` is written atomically (SB3 writes it into a staging
    folder, it is then moved into place); ``best_model.zip`` in ``best_model_save_path``
    too, with the sidecar ``best_model.json`` (steps, cumulative wall time from ``clock``,
    mean return) and the statistics ``vecnormalize.pkl`` beside it (when the model has a
    ``VecNormalize``).
    """

    def __init__(
        self,
        eval_seed: int,
        eval_env: Any,
        *,
        log_path: str | None = None,
        best_model_save_path: str | None = None,
        clock: WallClock | None = None,
        **kwargs: Any,
    ) -> None:
        self.log_dir = None if log_path is None else Path(log_path)
        staging = None if self.log_dir is None else str(self.log_dir / STAGING)
        super().__init__(eval_env, log_path=staging, best_model_save_path=None, **kwargs)
        self.eval_seed = eval_seed
        self.clock = clock
        self.best_dir = None if best_model_save_path is None else Path(best_model_save_path)

    @property
    def npz_path(self) -> Path | None:
        return None if self.log_dir is None else self.log_dir / "evaluations.npz"

    def resume_from(self, timesteps: int) -> None:
        """Continue ``evaluations.npz``: keep its evaluations at ``<= timesteps`` (later
        ones belong to the branch being replaced) and the best mean return among them.

        A ``best_model.zip`` whose ``best_model.json`` says it is from after ``timesteps``
        is renamed ``best_model.replaced_<n>.zip`` (with its JSON and statistics), so the
        best model is always one on the kept curve.
        """
        path = self.npz_path
        if path is None or not path.is_file():
            return
        with open_regular(path) as fh, np.load(fh) as data:
            keep = np.asarray(data["timesteps"]) <= timesteps
            self.evaluations_timesteps = [int(t) for t in np.asarray(data["timesteps"])[keep]]
            self.evaluations_results = [list(r) for r in np.asarray(data["results"])[keep]]
            self.evaluations_length = [[int(x) for x in r]
                                       for r in np.asarray(data["ep_lengths"])[keep]]  # fmt: skip
        if self.evaluations_results:
            means = [float(np.mean(r)) for r in self.evaluations_results]
            self.best_mean_reward = max(means)
            self.last_mean_reward = means[-1]
        if self.best_dir is not None:
            _set_aside_later_best(self.best_dir, timesteps)

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if evaluating:
            self.eval_env.seed(self.eval_seed)
        best = self.best_mean_reward
        ok = bool(super()._on_step())
        if evaluating and self.log_dir is not None:
            os.replace(self.log_dir / STAGING / "evaluations.npz", self.log_dir / "evaluations.npz")
        if evaluating and self.best_dir is not None and self.best_mean_reward > best:
            meta = {**checkpoint_meta(self.model, self.clock),
                    "mean_reward": float(self.best_mean_reward)}  # fmt: skip
            save_checkpoint(
                self.model, self.best_dir / "best_model.zip", self.best_dir / "vecnormalize.pkl",
                meta,
            )  # fmt: skip
        return ok

    def _on_training_end(self) -> None:
        super()._on_training_end()
        if self.log_dir is not None and (self.log_dir / STAGING).is_dir():
            try:
                (self.log_dir / STAGING).rmdir()
            except OSError:  # not empty: an evaluation was interrupted; keep its file
                pass


def _set_aside_later_best(best_dir: Path, timesteps: int) -> None:
    meta = best_dir / "best_model.json"
    if not meta.is_file():
        return
    best_steps = int(json.loads(read_text(meta)).get("num_timesteps", -1))
    if best_steps <= timesteps:
        return
    for name in ("best_model.zip", "best_model.json", "vecnormalize.pkl"):
        old = best_dir / name
        if old.is_file():
            stem, dot, ext = name.partition(".")
            os.replace(old, old.with_name(f"{stem}.replaced_{best_steps}{dot}{ext}"))


def make_callbacks(
    run_dir: Path,
    eval_env: Any,
    *,
    n_envs: int,
    checkpoint_freq: int,
    eval_freq: int,
    n_eval_episodes: int,
    eval_seed: int = 0,
    extra: list[BaseCallback] | None = None,
    clock: WallClock | None = None,
    resume_timesteps: int | None = None,
    algo: str = "ppo",
) -> CallbackList:
    """Checkpoints ``<algo>_<n>_steps.zip`` in ``run_dir/checkpoints`` (off-policy ones
    with their replay buffer) and evaluation in ``run_dir/eval``.

    The evaluation reseeds its env with ``eval_seed`` every time, so with
    ``n_eval_episodes`` equal to the eval env's size every evaluation runs the same
    episodes (same missions, headings, currents and noise): successive checkpoints are
    compared with common random numbers and ``best_model.zip`` is picked on a paired basis.
    With ``resume_timesteps`` the evaluation continues the run's ``eval/evaluations.npz``
    (:meth:`SeededEvalCallback.resume_from`).
    """
    cbs: list[BaseCallback] = []
    if checkpoint_freq > 0:
        cbs.append(
            AtomicCheckpointCallback(
                save_freq=max(checkpoint_freq // n_envs, 1),
                save_path=str(run_dir / "checkpoints"),
                name_prefix=algo,
                save_vecnormalize=True,
                save_replay_buffer=algo != "ppo",
                clock=clock,
            )  # fmt: skip
        )
    if eval_freq > 0:
        cb = SeededEvalCallback(
            eval_seed, eval_env, n_eval_episodes=n_eval_episodes,
            eval_freq=max(eval_freq // n_envs, 1), log_path=str(run_dir / "eval"),
            best_model_save_path=str(run_dir / "eval"), deterministic=True, verbose=1,
            clock=clock,
        )  # fmt: skip
        if resume_timesteps is not None:
            cb.resume_from(resume_timesteps)
        cbs.append(cb)
    cbs.extend(extra or [])
    return CallbackList(cbs)
