"""rl-baselines3-zoo files for ``AUVWaypoint-v0``, derived from ``baselines/hyperparams/<algo>.yml``.

The zoo keys its hyperparameter files by env id, one entry per id, so each observation
preset of the project's files (``ppo.yml``, ``sac.yml``, ``td3.yml``) gets its own zoo file
``baselines/hyperparams/zoo_<algo>_<preset>.yml`` with the single key ``AUVWaypoint-v0``
(:func:`zoo_entry` converts; ``python -m baselines.zoo --write`` regenerates them,
``--check`` tells whether they are current). Training and replaying (``pip install
'auv_gym[zoo]'``; ``--algo sac`` / ``td3`` with their files alike)::

    python -m rl_zoo3.train --algo ppo --env AUVWaypoint-v0 --gym-packages auv_gym \\
        -conf baselines/hyperparams/zoo_ppo_paper.yml -f logs/ \\
        --eval-env-kwargs obs_mode:"'paper'" current_model:"'none'" sigma:0.05 \\
            random_mission_waypoints:2
    python -m rl_zoo3.enjoy --algo ppo --env AUVWaypoint-v0 --gym-packages auv_gym \\
        -f logs/ --no-render -n 2000

(:func:`train_command` / :func:`enjoy_command` give these argument lists for any preset.)
``--eval-env-kwargs`` matters: the zoo passes a file's ``env_kwargs`` to the training envs
only, and builds its evaluation env (``EvalCallback``, Optuna trials) with none, i.e. the
default config, whose observation differs from the extended preset's. The keywords given
are the training ones less the control step ``dt`` (:func:`baselines.training.eval_env_kwargs`):
the project evaluates at the env's default ``dt``, as this trainer's ``EvalCallback`` does.

Optuna tuning (``-optimize``): each trial trains with PPO keywords drawn by the zoo's PPO
sampler (``rl_zoo3.hyperparams_opt.sample_ppo_params``: ``n_steps``, ``batch_size``,
``gamma``, ``gae_lambda``, learning rate, entropy coefficient, clip range, epochs,
gradient clip, net size and activation) over the entry's others, and scores it by the
objective the zoo maximises: ``EvalCallback.last_mean_reward``, the mean return of
``--eval-episodes`` deterministic episodes of the evaluation env at the trial's last
evaluation. The env's return is minus the mission cost (``docs/MODEL.md``: the time plus
``epsilon`` times the integrated squared control, plus 100 per lost episode), so the study
minimises the mean mission cost. ``--storage sqlite:///tune.db --study-name auv`` (or a
``.log`` journal file) keeps the study across runs and processes. Evaluation episodes are
not seeded per trial, so trials are compared on different random missions: use enough
``--eval-episodes`` for the differences to exceed the noise.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from auv_gym.files import read_text
from auv_gym.io import write_text_atomic
from auv_gym.validation import check_choice, missing_extra
from baselines.training.args import ALGOS, hyperparams_path

try:
    import yaml
except ImportError as _exc:
    raise missing_extra("yaml", "learn", "the zoo files (baselines.zoo)", _exc) from _exc

#: The env id the zoo files are keyed by.
ENV_ID = "AUVWaypoint-v0"
#: Folder of the zoo files (beside the project's ``ppo.yml``).
ZOO_DIR = Path(__file__).resolve().parent.parent / "hyperparams"
_HEADER = """\
# rl-baselines3-zoo hyperparameters for {env_id}, algo {algo}, preset {preset!r}. GENERATED
# from baselines/hyperparams/{algo}.yml by `python -m baselines.zoo --write`: edit {algo}.yml,
# not this. Use (see baselines/zoo/__init__.py for why --eval-env-kwargs):
#   python -m rl_zoo3.train --algo {algo} --env {env_id} --gym-packages auv_gym \\
#     -conf {conf} -f logs/ --eval-env-kwargs {eval_kwargs}
"""


def _check_algo(algo: str) -> None:
    check_choice("algo", algo, ALGOS)


def presets(path: str | os.PathLike[str] | None = None, algo: str = "ppo") -> list[str]:
    """The presets (entries) of the project's hyperparameter file (``<algo>.yml``)."""
    _check_algo(algo)
    return list(yaml.safe_load(read_text(path or hyperparams_path(algo))))


def zoo_path(preset: str, folder: str | os.PathLike[str] | None = None, algo: str = "ppo") -> Path:
    """``<folder>/zoo_<algo>_<preset>.yml`` (default folder :data:`ZOO_DIR`)."""
    _check_algo(algo)
    return Path(folder or ZOO_DIR) / f"zoo_{algo}_{preset}.yml"


def zoo_entry(
    preset: str, path: str | os.PathLike[str] | None = None, algo: str = "ppo"
) -> dict[str, Any]:
    """The zoo entry of ``preset``: the same env keywords, envs, budget and keywords.

    Reward normalisation becomes the zoo's ``normalize: {norm_obs: false, norm_reward:
    true}`` (the zoo passes ``gamma`` to ``VecNormalize`` itself, as this trainer does);
    ``lin_<x>`` schedules keep their zoo spelling; an off-policy entry's action noise keeps
    the zoo's ``noise_type`` / ``noise_std``.
    """
    from baselines.training import load_hyperparams  # stable-baselines3

    _check_algo(algo)
    hp = load_hyperparams(preset, path, algo=algo)
    entry: dict[str, Any] = {
        "env_kwargs": dict(hp.env_kwargs),
        "n_envs": hp.n_envs,
        "n_timesteps": float(hp.n_timesteps),
    }
    if hp.normalize_reward:
        entry["normalize"] = {"norm_obs": False, "norm_reward": True}
    if hp.action_noise is not None:
        entry["noise_type"] = hp.action_noise["type"]
        entry["noise_std"] = hp.action_noise["std"]
    entry.update(hp.algo_kwargs)
    return entry


def eval_kwargs(
    preset: str, path: str | os.PathLike[str] | None = None, algo: str = "ppo"
) -> dict[str, Any]:
    """The evaluation env's keywords: the training ones without ``dt``."""
    from baselines.training import eval_env_kwargs  # stable-baselines3

    return eval_env_kwargs(zoo_entry(preset, path, algo)["env_kwargs"])


def kwargs_args(kwargs: dict[str, Any]) -> list[str]:
    """``--env-kwargs``-style tokens ``name:<python literal>`` (the zoo ``eval``s values)."""
    return [f"{k}:{v!r}" for k, v in kwargs.items()]


def render_file(preset: str, path: str | os.PathLike[str] | None = None, algo: str = "ppo") -> str:
    """The text of ``zoo_<algo>_<preset>.yml``."""
    conf = f"baselines/hyperparams/{zoo_path(preset, algo=algo).name}"
    ev = " ".join(f'{k}:"{v!r}"' if isinstance(v, str) else f"{k}:{v!r}"
                  for k, v in eval_kwargs(preset, path, algo).items())  # fmt: skip
    header = _HEADER.format(env_id=ENV_ID, algo=algo, preset=preset, conf=conf, eval_kwargs=ev)
    body = yaml.safe_dump({ENV_ID: zoo_entry(preset, path, algo)}, sort_keys=False)
    return header + "\n" + body


def _all() -> list[tuple[str, str]]:
    return [(algo, s) for algo in ALGOS for s in presets(algo=algo)]


def write_files(folder: str | os.PathLike[str] | None = None) -> list[Path]:
    """(Re)write every algorithm's and preset's zoo file atomically; returns their paths."""
    return [
        write_text_atomic(zoo_path(s, folder, algo), render_file(s, algo=algo))
        for algo, s in _all()
    ]


def stale_files(folder: str | os.PathLike[str] | None = None) -> list[Path]:
    """The zoo files that are missing or differ from :func:`render_file`."""
    out = []
    for algo, s in _all():
        p = zoo_path(s, folder, algo)
        if not p.is_file() or read_text(p) != render_file(s, algo=algo):
            out.append(p)
    return out


def train_command(
    preset: str,
    log_folder: str,
    *,
    n_timesteps: int | None = None,
    seed: int | None = None,
    extra: list[str] | None = None,
    algo: str = "ppo",
) -> list[str]:
    """``python -m rl_zoo3.train`` arguments (without the interpreter) for ``preset``."""
    args = ["-m", "rl_zoo3.train", "--algo", algo, "--env", ENV_ID, "--gym-packages",
            "auv_gym", "-conf", str(zoo_path(preset, algo=algo)), "-f", log_folder,
            "--eval-env-kwargs", *kwargs_args(eval_kwargs(preset, algo=algo))]  # fmt: skip
    if n_timesteps is not None:
        args += ["-n", str(int(n_timesteps))]
    if seed is not None:
        args += ["--seed", str(int(seed))]
    return args + list(extra or [])


def enjoy_command(
    log_folder: str,
    n_timesteps: int = 1000,
    extra: list[str] | None = None,
    algo: str = "ppo",
) -> list[str]:
    """``python -m rl_zoo3.enjoy`` arguments replaying the latest run in ``log_folder``."""
    _check_algo(algo)
    return ["-m", "rl_zoo3.enjoy", "--algo", algo, "--env", ENV_ID, "--gym-packages",
            "auv_gym", "-f", log_folder, "--no-render", "-n", str(int(n_timesteps)),
            *(extra or [])]  # fmt: skip
