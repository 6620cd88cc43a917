"""Rerunning an interrupted training run: what a sweep does with the run folder that a
killed attempt (SIGKILL, Ctrl-C, a time limit, a crash) left behind.

:func:`rerun_args` looks at ``<runs_dir>/<run-name>/``. It acts only on a folder whose
``args.json`` records this very run (every :class:`TrainArgs` field equal, except
``resume`` and ``force``); any other folder is left to :func:`~baselines.training.train`,
which refuses it. This run's folder is then

- complete (``model.zip`` beside ``model.json``, both written atomically): it is kept as
  it is and its record returned -- a completed run is never deleted or retrained;
- interrupted with a checkpoint ``checkpoints/<algo>_<n>_steps.zip`` (``n`` below the
  total): the run resumes from the newest;
- interrupted without one: the folder is moved aside to
  ``<runs_dir>/.interrupted/<run-name>.<UTC time>`` and the run starts from a clean one.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

from baselines.shipped import check_record_keys
from baselines.training.args import TrainArgs
from baselines.training.artifacts import checkpoint_steps
from baselines.training.hyperparams import load_hyperparams

#: Where the folders of interrupted runs without a checkpoint are moved, under ``runs_dir``.
INTERRUPTED_DIR = ".interrupted"
_IGNORED = ("resume", "force")


def _recorded_args(run_dir: Path) -> dict[str, Any] | None:
    """The ``args`` of ``run_dir/args.json``; ``None`` if it is missing or unreadable. One
    written before a key was renamed (``args.setting``, now ``preset``) is a ``ValueError``
    naming the key, not silently another run."""
    path = run_dir / "args.json"
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        args = data["args"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    check_record_keys(data, str(path))
    return args if isinstance(args, dict) else None


def is_this_run(run_dir: Path, args: TrainArgs) -> bool:
    """Whether ``run_dir/args.json`` records ``args`` 's run (``resume``/``force`` aside)."""
    recorded = _recorded_args(run_dir)
    if recorded is None:
        return False
    wanted = json.loads(json.dumps(dataclasses.asdict(args)))
    return all(recorded.get(k) == v for k, v in wanted.items() if k not in _IGNORED)


def latest_checkpoint(run_dir: Path, algo: str, total: int) -> Path | None:
    """The newest ``checkpoints/<algo>_<n>_steps.zip`` with ``n < total`` (one at the total
    or past it has nothing left to train), ``None`` if there is none."""
    found = []
    for path in (run_dir / "checkpoints").glob(f"{algo}_*_steps.zip"):
        named = checkpoint_steps(path)
        if named is not None and named[0] == algo and int(named[1]) < total and path.is_file():
            found.append((int(named[1]), path))
    return max(found)[1] if found else None


def move_aside(run_dir: Path) -> Path:
    """Move ``run_dir`` to ``<runs_dir>/.interrupted/<name>.<UTC time>[.<k>]``; the new path."""
    folder = run_dir.parent / INTERRUPTED_DIR
    folder.mkdir(exist_ok=True)
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    dest, k = folder / f"{run_dir.name}.{stamp}", 1
    while dest.exists():
        dest, k = folder / f"{run_dir.name}.{stamp}.{k}", k + 1
    run_dir.rename(dest)
    return dest


def rerun_args(args: TrainArgs) -> tuple[TrainArgs, dict[str, Any] | None]:
    """How to (re)run ``args`` 's run given what its folder holds (module docstring):
    ``(args, None)`` to train as asked, ``(args with resume=<checkpoint>, None)`` to
    resume, or ``(args, record)`` when the run is complete (``record``: its
    ``model.json``). With ``args.force`` nothing is looked at (the trainer then clears the
    folder, as asked)."""
    run_dir = Path(args.runs_dir) / args.name
    if args.force or not run_dir.is_dir() or not is_this_run(run_dir, args):
        return args, None
    model, record = run_dir / "model.zip", run_dir / "model.json"
    if model.is_file() and record.is_file():
        return args, json.loads(record.read_text(encoding="utf-8"))
    hp = load_hyperparams(args.preset, args.hyperparams_file, algo=args.algo)
    checkpoint = latest_checkpoint(run_dir, args.algo, args.total_timesteps or hp.n_timesteps)
    if checkpoint is not None:
        return dataclasses.replace(args, resume=str(checkpoint), force=False), None
    moved = move_aside(run_dir)
    print(f"rerun: {run_dir} was interrupted before its first checkpoint; moved to {moved}")
    return args, None


__all__ = ["INTERRUPTED_DIR", "is_this_run", "latest_checkpoint", "move_aside", "rerun_args"]
