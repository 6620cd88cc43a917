"""What a training run writes and ships: models, their JSON sidecars, the statistics.

- A checkpoint ``<name>.zip`` has a sidecar ``<name>.json`` (steps, cumulative wall time)
  and its reward-normalisation statistics: ``<algo>_vecnormalize_<n>_steps.pkl`` beside
  ``checkpoints/<algo>_<n>_steps.zip`` (SB3's names; ``<algo>`` is ``ppo``, ``sac`` or
  ``td3``), ``vecnormalize.pkl`` beside ``model.zip`` and ``eval/best_model.zip``.
  Off-policy checkpoints also keep the replay buffer,
  ``<algo>_replay_buffer_<n>_steps.pkl``, so a resumed run samples the same transitions. Every file is written atomically, the sidecar
  and the statistics first, so a reader never finds a model without them.
- Loading a damaged checkpoint or statistics file is a ``ValueError`` naming the file.
- :func:`ship_model` copies a model into ``baselines/models/<algo>_<preset>.zip`` with its
  JSON record (the JSON first); :func:`check_best_is_this_runs` refuses to ship a
  ``best_model.zip`` that is not the best of the run's own evaluations.
"""

from __future__ import annotations

import json
import os
import pickle
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecNormalize

from auv_gym.files import open_regular, read_bytes, read_text
from auv_gym.io import write_atomic, write_json_atomic
from auv_gym.validation import check_choice
from baselines.training.hyperparams import ALGO_CLASSES, ALGOS, PRESETS

#: Where shipped models live (``<algo>_<preset>.zip`` + ``<algo>_<preset>.json``).
MODELS_DIR = Path(__file__).resolve().parent.parent / "models"


class WallClock:
    """Training wall time across resumes: ``offset`` seconds before plus time since start."""

    def __init__(self, offset: float = 0.0) -> None:
        self.offset = float(offset)
        self.t0 = time.perf_counter()

    def elapsed(self) -> float:
        return self.offset + time.perf_counter() - self.t0


def checkpoint_meta(model: Any, clock: WallClock | None) -> dict[str, Any]:
    """A checkpoint's sidecar: its step count and the cumulative wall time (or ``None``)."""
    return {
        "num_timesteps": int(model.num_timesteps),
        "wall_time_s": None if clock is None else round(clock.elapsed(), 3),
    }


def save_model_atomic(model: Any, path: str | os.PathLike[str]) -> Path:
    """``model.save`` into a temporary file beside ``path``, then ``os.replace`` it there."""
    return write_atomic(path, lambda fh: model.save(fh))


def save_vecnormalize_atomic(venv: Any, path: str | os.PathLike[str]) -> Path:
    """``VecNormalize.save`` (a pickle of the wrapper), written atomically."""
    return write_atomic(path, lambda fh: pickle.dump(venv, fh))


def save_checkpoint(
    model: Any, path: Path, stats_path: Path | None, meta: Mapping[str, Any]
) -> Path:
    """A checkpoint ``path`` (.zip) with its sidecar ``path.with_suffix('.json')`` (``meta``)
    and the reward-normalisation statistics at ``stats_path``; sidecar and statistics first.
    """
    venv = model.get_vec_normalize_env()
    if stats_path is not None and venv is not None:
        save_vecnormalize_atomic(venv, stats_path)
    write_json_atomic(path.with_suffix(".json"), dict(meta))
    return save_model_atomic(model, path)


def checkpoint_steps(checkpoint: Path) -> tuple[str, str] | None:
    """``("sac", "2000")`` for ``sac_2000_steps.zip`` (SB3's checkpoint names), else ``None``."""
    algo, _, rest = checkpoint.stem.partition("_")
    steps = rest.removesuffix("_steps")
    if algo in ALGOS and rest.endswith("_steps") and steps.isdigit():
        return algo, steps
    return None


def vecnormalize_candidates(checkpoint: Path) -> list[Path]:
    """Where the statistics of ``checkpoint`` may be, in the order they are looked for."""
    out = []
    named = checkpoint_steps(checkpoint)
    if named is not None:
        out.append(checkpoint.with_name(f"{named[0]}_vecnormalize_{named[1]}_steps.pkl"))
    out.append(checkpoint.with_name("vecnormalize.pkl"))
    return out


def replay_buffer_path(checkpoint: str | os.PathLike[str]) -> Path | None:
    """The replay buffer saved with an off-policy checkpoint, ``None`` if there is none."""
    named = checkpoint_steps(Path(checkpoint))
    if named is None:
        return None
    path = Path(checkpoint).with_name(f"{named[0]}_replay_buffer_{named[1]}_steps.pkl")
    return path if path.is_file() else None


def save_replay_buffer_atomic(model: Any, path: str | os.PathLike[str]) -> Path:
    """``model.save_replay_buffer`` (a pickle of the buffer), written atomically."""
    return write_atomic(path, lambda fh: model.save_replay_buffer(fh))


def vecnormalize_path(checkpoint: str | os.PathLike[str]) -> Path | None:
    """The reward-normalisation statistics saved with ``checkpoint``, ``None`` if none."""
    for p in vecnormalize_candidates(Path(checkpoint)):
        if p.is_file():
            return p
    return None


def checkpoint_wall_time(checkpoint: str | os.PathLike[str]) -> float | None:
    """Cumulative training wall time at ``checkpoint`` from its JSON sidecar
    (``<name>.json``: ``wall_time_s``), ``None`` if there is none."""
    meta = Path(checkpoint).with_suffix(".json")
    if not meta.is_file():
        return None
    value = json.loads(read_text(meta)).get("wall_time_s")
    return None if value is None else float(value)


def load_vecnormalize(path: str | os.PathLike[str] | None, venv: Any) -> VecNormalize:
    """``VecNormalize.load(path, venv)``; a damaged file is a ``ValueError`` naming it."""
    try:
        stats = pickle.loads(read_bytes(str(path)))  # what VecNormalize.load does
        if not isinstance(stats, VecNormalize):
            raise TypeError(f"it holds a {type(stats).__name__}, not VecNormalize statistics")
        stats.set_venv(venv)
        return stats
    except Exception as exc:  # unpickling a damaged file can raise almost anything
        raise ValueError(f"{path} is not readable VecNormalize statistics: {exc!r}") from exc


def load_checkpoint(
    path: str | os.PathLike[str], env: Any, algo: str = "ppo", **kwargs: Any
) -> Any:
    """``<ALGO>.load(path, env)`` on the CPU (``algo`` one of :data:`ALGOS`); a damaged or
    mismatching file (another algorithm's included) is a ``ValueError``."""
    check_choice("algo", algo, ALGOS)
    try:
        with open_regular(path) as fh:
            return ALGO_CLASSES[algo].load(fh, env=env, device="cpu", **kwargs)
    except Exception as exc:  # a damaged zip or pickle can raise almost anything
        raise ValueError(f"{path} is not a loadable {algo.upper()} checkpoint: {exc!r}") from exc


def load_model(path: str | os.PathLike[str], algo: str | None = None) -> Any:
    """A saved model on the CPU, of ``algo`` or else of the ``algo`` its JSON record
    (``<name>.json`` beside it) names (``"ppo"`` for records without one: old runs)."""
    path = Path(path)
    if algo is None:
        meta = path.with_suffix(".json")
        record = json.loads(read_text(meta)) if meta.is_file() else {}
        algo = str(record.get("algo") or "ppo") if isinstance(record, dict) else "ppo"
    check_choice("algo", algo, ALGOS)
    with open_regular(path) as fh:
        return ALGO_CLASSES[algo].load(fh, device="cpu")


def eval_record(run_dir: Path) -> dict[str, Any]:
    """The last and the best evaluation (mean return at the default dt) and their steps."""
    path = run_dir / "eval" / "evaluations.npz"
    if not path.is_file():
        return {"last_eval_mean_return": None, "best_eval_mean_return": None,
                "best_eval_timesteps": None}  # fmt: skip
    with open_regular(path) as fh, np.load(fh) as data:
        means = data["results"].mean(axis=1)
        steps = data["timesteps"]
    best = int(np.argmax(means))
    return {
        "last_eval_mean_return": float(means[-1]),
        "best_eval_mean_return": float(means[best]),
        "best_eval_timesteps": int(steps[best]),
        "eval_curve": [[int(t), round(float(m), 4)] for t, m in zip(steps, means, strict=True)],
    }


def check_best_is_this_runs(best: Path, record: Mapping[str, Any]) -> None:
    """Refuse a ``best_model.zip`` that is not the best of this run's evaluations
    (``record["best_eval_timesteps"]``, from :func:`eval_record`)."""
    meta = best.with_suffix(".json")
    steps = record.get("best_eval_timesteps")
    found = None
    if best.is_file() and meta.is_file():
        found = json.loads(read_text(meta)).get("num_timesteps")
    if steps is None or found != steps:
        raise ValueError(
            f"ship_best: {best} is not the best evaluation of this run (evaluations best at "
            f"{steps} steps, the file is from {found}); nothing shipped, the final model is "
            f"{best.parent.parent / 'model.zip'}"
        )


def check_ship_preset(preset: str, folder: Path) -> None:
    """A shipped model's preset: one of :data:`PRESETS` in :data:`MODELS_DIR`, any plain
    name elsewhere."""
    if folder.resolve() == MODELS_DIR:
        check_choice("preset", preset, PRESETS)
    elif not preset or "/" in preset or os.sep in preset:
        raise ValueError(f"preset must be a plain name to ship; got {preset!r}")


def ship_model(
    model_path: str | os.PathLike[str],
    preset: str,
    record: Mapping[str, Any],
    models_dir: str | os.PathLike[str] | None = None,
    algo: str = "ppo",
) -> Path:
    """Copy ``model_path`` to ``<models_dir>/<algo>_<preset>.zip`` with its JSON record.

    Both files are written atomically (unique temporary names, removed on failure), the
    JSON first: a reader never finds a new zip beside an old record or no record.
    """
    folder = Path(models_dir) if models_dir is not None else MODELS_DIR
    check_ship_preset(preset, folder)
    check_choice("algo", algo, ALGOS)
    dest = folder / f"{algo}_{preset}.zip"
    data = read_bytes(model_path)
    write_json_atomic(dest.with_suffix(".json"), dict(record))
    write_atomic(dest, lambda fh: fh.write(data))
    return dest


def ship_run(
    run_dir: Path,
    preset: str,
    record: Mapping[str, Any],
    *,
    best: bool,
    models_dir: str = "",
    algo: str = "ppo",
) -> Path:
    """Ship this run's ``model.zip``, or with ``best`` its ``eval/best_model.zip`` (checked
    by :func:`check_best_is_this_runs`; the record then gives the best model's steps and
    wall time)."""
    folder = models_dir or None
    if not best:
        return ship_model(run_dir / "model.zip", preset, {**record, "shipped": "model.zip"},
                          folder, algo)  # fmt: skip
    path = run_dir / "eval" / "best_model.zip"
    check_best_is_this_runs(path, record)
    wall = checkpoint_wall_time(path)
    shipped = {**record, "shipped": "eval/best_model.zip",
               "total_timesteps": record["best_eval_timesteps"],
               "wall_time_s": None if wall is None else round(wall, 1)}  # fmt: skip
    return ship_model(path, preset, shipped, folder, algo)


def shipped_model_path(
    preset: str, models_dir: str | os.PathLike[str] | None = None, algo: str = "ppo"
) -> Path:
    """``baselines/models/<algo>_<preset>.zip``."""
    check_choice("preset", preset, PRESETS)
    check_choice("algo", algo, ALGOS)
    folder = Path(models_dir) if models_dir is not None else MODELS_DIR
    return folder / f"{algo}_{preset}.zip"


def load_shipped_model(
    preset: str, models_dir: str | os.PathLike[str] | None = None, algo: str = "ppo"
) -> Any:
    """``<ALGO>.load`` of a shipped model on the CPU (``FileNotFoundError`` if absent)."""
    path = shipped_model_path(preset, models_dir, algo)
    if not path.is_file():
        raise FileNotFoundError(f"no shipped model at {path}; train one with auv-gym train")
    with open_regular(path) as fh:
        return ALGO_CLASSES[algo].load(fh, device="cpu")
