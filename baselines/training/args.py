"""The arguments of one training run, and what it returns (no stable-baselines3 import:
the command line builds its ``train`` options from :class:`TrainArgs`).

``auv-gym train`` (:mod:`baselines.cli`) parses its command line into a :class:`TrainArgs`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from auv_gym.validation import check_choice, check_int

#: The folder of the versioned hyperparameter files ``<algo>.yml``.
HYPERPARAMS_DIR = Path(__file__).resolve().parent.parent / "hyperparams"
#: The algorithms the trainer trains (their stable-baselines3 classes:
#: :data:`baselines.training.hyperparams.ALGO_CLASSES`).
ALGOS: tuple[str, ...] = ("ppo", "sac", "td3")


def hyperparams_path(algo: str = "ppo") -> Path:
    """``baselines/hyperparams/<algo>.yml``."""
    check_choice("algo", algo, ALGOS)
    return HYPERPARAMS_DIR / f"{algo}.yml"


def _arg(default: Any, help: str, **cli: Any) -> Any:
    """A :class:`TrainArgs` field: its default, and the help (and ``cli`` options: ``min``
    and ``max`` of an integer, checked here too; ``choices``; ``negatable=False`` for a
    plain ``--flag``) of the ``auv-gym train`` option generated from it."""
    return field(default=default, metadata={"help": help, **cli})


@dataclass(frozen=True)
class TrainArgs:
    """Arguments of one training run; ``auv-gym train`` has one option per field (dashes
    for underscores), generated from the fields' types, defaults and help below. The
    evaluation env uses ``seed + 1_000_000``; ``run_name``, ``runs_dir`` give the run folder
    ``<runs_dir>/<run_name>``; an existing run is refused unless ``force`` (or ``resume``).
    """

    preset: str = _arg("paper", "observation preset: an entry of the YAML file")
    hyperparams: str = _arg(
        "", "hyperparameter YAML file ('': the shipped <algo>.yml, e.g. ppo.yml)"
    )
    seed: int = _arg(0, "seed of the algorithm and of sub-environment i (seed + i)", min=0)
    total_timesteps: int = _arg(0, "env steps to train; 0 = the YAML's n_timesteps", min=0)
    run_name: str = _arg("", "folder under runs-dir; '' = <algo>-<preset>-s<seed>")
    runs_dir: str = _arg("runs", "root folder of the runs")
    resume: str = _arg("", "checkpoint .zip to continue from")
    force: bool = _arg(
        False, "clear an existing run folder of the same name first", negatable=False
    )
    checkpoint_freq: int = _arg(100_000, "env steps between checkpoints (0 = none)", min=0)
    eval_freq: int = _arg(
        100_000, "env steps between evaluations at the default dt (0 = none)", min=0
    )
    n_eval_episodes: int = _arg(64, "episodes per evaluation (= eval-envs: one each, CRN)", min=1)
    eval_envs: int = _arg(64, "sub-environments of the evaluation env", min=1, max=4096)
    progress_bar: bool = _arg(True, "SB3's progress bar")
    tensorboard: bool = _arg(True, "write TensorBoard logs to <run>/tb")
    torch_threads: int = _arg(
        1, "torch intra-op threads (1 is fastest for small MLPs)", min=1, max=256
    )
    ship: bool = _arg(False, "copy the model to <models-dir>/<algo>_<preset>.zip")
    ship_best: bool = _arg(False, "ship this run's best evaluated model, not the final one")
    models_dir: str = _arg("", "where --ship writes ('': the shipped baselines/models)")
    algo: str = _arg("ppo", "stable-baselines3 algorithm", choices=ALGOS)

    def __post_init__(self) -> None:
        check_choice("algo", self.algo, ALGOS)
        for f in fields(self):
            if "min" in f.metadata:
                check_int(f.name, getattr(self, f.name), f.metadata["min"], f.metadata.get("max"))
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
        return self.run_name or f"{self.algo}-{self.preset}-s{self.seed}"

    @property
    def hyperparams_file(self) -> str:
        """The YAML file: ``hyperparams``, or the algorithm's shipped file when empty."""
        return self.hyperparams or str(hyperparams_path(self.algo))


@dataclass(frozen=True)
class TrainResult:
    """What :func:`baselines.training.train` produced."""

    run_dir: Path
    model_path: Path
    total_timesteps: int
    wall_time: float
    record: dict[str, Any]
