"""Sweep tasks: a key, a callable named ``"module:function"`` and JSON-able keywords.

A :class:`Task` is data, so it travels to a process-pool worker or a Ray node as plain
JSON; the worker imports the function by name (:func:`resolve`) and calls it with the
keywords (:func:`execute`). A task's result must be JSON-able; it is returned exactly as
``json.loads(json.dumps(result))``, so every backend hands the driver the same values.

Built-in task functions (the sweep's own; others plug in theirs by name):

- :func:`rollout`: a short seeded episode sequence of ``AUVWaypoint-v0`` under a
  proportional steering law, a cheap deterministic task;
- :func:`train_run`: one training run of :func:`baselines.training.train` (PPO, SAC or TD3);
- :func:`flaky`: fails its first attempts, then succeeds (retries and fault handling).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import re
import time
import traceback
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from auv_gym.validation import check_range
from baselines.training.args import ALGOS, TrainArgs

#: Keys name result files ``<key>.json``: letters, digits, ``. _ = + -``, no leading dot.
KEY_PATTERN = re.compile(r"[A-Za-z0-9_=+\-][A-Za-z0-9._=+\-]{0,199}")
#: The most tasks one sweep may hold (a spec's grid is refused by its size before it is built).
MAX_TASKS = 100_000
#: The most JSON values (containers and scalars, counted expanded) a spec may describe.
MAX_SPEC_VALUES = 5_000_000
#: The longest per-attempt time limit, in seconds (about 116 days).
MAX_TIMEOUT = 1e7


@dataclass(frozen=True)
class Task:
    """One unit of work: ``resolve(fn)(**kwargs)`` whose JSON result goes to ``<key>.json``.

    ``timeout``: seconds one attempt may run before its worker (with its process group)
    is killed and the attempt counts as failed; ``None``: the sweep's ``task_timeout``.
    """

    key: str
    fn: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    timeout: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not KEY_PATTERN.fullmatch(self.key):
            raise ValueError(
                f"task key must match {KEY_PATTERN.pattern} (it names <key>.json); got {self.key!r}"
            )
        if not isinstance(self.fn, str) or self.fn.count(":") != 1:
            raise ValueError(f"task {self.key}: fn must be 'module:function'; got {self.fn!r}")
        if not isinstance(self.kwargs, Mapping):
            raise TypeError(f"task {self.key}: kwargs must be a mapping; got {self.kwargs!r}")
        try:
            plain = json.loads(json.dumps(dict(self.kwargs)))
        except (TypeError, ValueError, RecursionError) as exc:
            raise TypeError(f"task {self.key}: kwargs must be JSON-able ({exc})") from None
        object.__setattr__(self, "kwargs", plain)
        if self.timeout is not None:
            object.__setattr__(
                self, "timeout", check_timeout(f"task {self.key}: timeout", self.timeout)
            )

    def spec(self) -> dict[str, Any]:
        """The task as JSON: ``{"key", "fn", "kwargs"}``."""
        return {"key": self.key, "fn": self.fn, "kwargs": self.kwargs}


def check_timeout(name: str, value: Any) -> float:
    """A per-attempt time limit: a finite number of seconds in ``(0, MAX_TIMEOUT]``."""
    return check_range(name, value, 0.0, MAX_TIMEOUT, lo_open=True)


def resolve(fn: str) -> Callable[..., Any]:
    """The function named ``"package.module:function"``."""
    module, _, name = fn.partition(":")
    obj = getattr(importlib.import_module(module), name, None)
    if not callable(obj):
        raise ValueError(f"fn must name a function 'module:function'; {fn!r} does not")
    return obj


def execute(fn: str, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Run one attempt in the worker; never raises for the task's own errors.

    Returns ``{"ok": True, "result": ..., "wall_s": ...}`` with the result round-tripped
    through JSON, or ``{"ok": False, "error": <traceback>, "wall_s": ...}``.
    """
    t0 = time.perf_counter()
    try:
        result = resolve(fn)(**kwargs)
        result = json.loads(json.dumps(result, allow_nan=True))
    except Exception:  # noqa: BLE001  (the task's failure is data for the driver)
        return {"ok": False, "error": traceback.format_exc(), "wall_s": time.perf_counter() - t0}
    return {"ok": True, "result": result, "wall_s": time.perf_counter() - t0}


# --------------------------------------------------------------------------- task functions


def rollout(
    seed: int,
    n_steps: int = 200,
    gain: float = 2.0,
    env_kwargs: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """``n_steps`` steps of ``AUVWaypoint-v0`` seeded ``seed`` under ``u = clip(gain phi)``.

    Episodes are restarted (continuing the env's generator) as they end. Returns the summed
    reward, the finished episodes' returns and end reasons, and the last observation.
    """
    import gymnasium as gym
    import numpy as np

    env = gym.make("AUVWaypoint-v0", **dict(env_kwargs or {}))
    obs, _ = env.reset(seed=int(seed))
    total, ep_return, returns, reasons = 0.0, 0.0, [], []
    for _ in range(int(n_steps)):
        action = np.clip([gain * float(obs[1])], -1.0, 1.0).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        ep_return += float(reward)
        if terminated or truncated:
            returns.append(ep_return)
            reasons.append(str(info.get("reason")))
            ep_return = 0.0
            obs, _ = env.reset()
    env.close()
    return {
        "seed": int(seed),
        "total_reward": total,
        "episode_returns": returns,
        "reasons": reasons,
        "last_obs": [float(x) for x in obs],
    }


def _train_args(named: Mapping[str, Any], options: Mapping[str, Any]) -> Any:
    """The :class:`baselines.training.TrainArgs` of a :func:`train_run` task (checked):
    ``named`` holds its named parameters, ``options`` the further ``TrainArgs`` fields."""
    algo, preset, seed = named["algo"], named["preset"], named["seed"]
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}; got {algo!r}")
    unknown = set(options) - {f.name for f in dataclasses.fields(TrainArgs)}
    if unknown:
        raise ValueError(f"train_run: unknown TrainArgs fields {sorted(unknown)}")
    values = {"progress_bar": False, **options, **named}
    return TrainArgs(**{**values, "run_name": named["run_name"] or f"{algo}-{preset}-s{seed}"})


def check_train_run(kwargs: Mapping[str, Any], local: bool = True) -> None:
    """Check a :func:`train_run` task's keywords in the driver, before it is submitted:
    the :class:`~baselines.training.TrainArgs` fields and ranges, the hyperparameter entry
    (the preset exists for the algorithm) and, when the tasks run on this machine
    (``local``), the runs folder."""
    from baselines.training import check_out_folder, load_hyperparams  # torch, SB3

    bound = inspect.signature(train_run).bind(**kwargs)
    bound.apply_defaults()
    named = dict(bound.arguments)
    args = _train_args(named, named.pop("options"))
    load_hyperparams(args.preset, args.hyperparams_file, algo=args.algo)
    if local:
        check_out_folder(Path(args.runs_dir), "runs_dir")


def check_tasks(tasks: Iterable[Any], local: bool = True) -> None:
    """Check, before anything is submitted, the keywords of the tasks whose function is one
    of this module's (a missing or unknown keyword, and :func:`check_train_run` for
    training runs); other functions are checked by their own call in the worker.
    ``local``: the tasks run on this machine (no Ray cluster address), so the folders
    they write are checked here too."""
    for t in tasks:
        module, _, name = t.fn.partition(":")
        if module != __name__ or name not in _BUILTINS:
            continue
        try:
            sig = inspect.signature(_BUILTINS[name])
            if all(p.kind is not p.VAR_KEYWORD for p in sig.parameters.values()):
                unknown = sorted(set(t.kwargs) - set(sig.parameters))
                if unknown:
                    raise ValueError(f"{name}: unknown keywords {unknown}; allowed: "
                                     f"{list(sig.parameters)}")  # fmt: skip
            sig.bind(**t.kwargs)
            if name == "train_run":
                check_train_run(t.kwargs, local)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"task {t.key}: {exc}") from None


def train_run(
    preset: str,
    seed: int,
    algo: str = "ppo",
    total_timesteps: int = 0,
    runs_dir: str = "runs",
    run_name: str = "",
    **options: Any,
) -> dict[str, Any]:
    """One run of :func:`baselines.training.train` (one process, ``torch_threads`` threads).

    ``options`` are further :class:`baselines.training.TrainArgs` fields. The run is written
    under ``<runs_dir>/<run_name or algo-preset-s<seed>>/`` on the worker's machine; the
    task's result is the run's record (steps, wall time, evaluation summary, paths).
    A rerun after an interrupted attempt resumes the run from its newest checkpoint,
    restarts it in a clean folder, or returns it when it is complete
    (:func:`baselines.training.resume.rerun_args`).
    """
    from baselines.training import rerun_args, ship_run, train  # torch, SB3

    named = {"preset": preset, "seed": seed, "algo": algo, "total_timesteps": total_timesteps,
             "runs_dir": runs_dir, "run_name": run_name}  # fmt: skip
    args, record = rerun_args(_train_args(named, options))
    run_dir = Path(args.runs_dir) / args.name
    if record is not None:  # completed by an attempt whose result never reached the driver
        if args.ship:
            ship_run(run_dir, args.preset, record, best=args.ship_best,
                     models_dir=args.models_dir, algo=args.algo)  # fmt: skip
        return {"run_dir": str(run_dir), "model_path": str(run_dir / "model.zip"), **record}
    res = train(args, command=f"sweep train_run {json.dumps(dataclasses.asdict(args))}")
    record = json.loads(json.dumps(res.record, default=str))
    return {"run_dir": str(res.run_dir), "model_path": str(res.model_path), **record}


def flaky(state_dir: str, key: str, fail_times: int, value: Any = None) -> Any:
    """Raise ``RuntimeError`` on the first ``fail_times`` calls for ``key``, then return ``value``.

    Calls are counted in ``<state_dir>/<key>.calls`` (append-only), so the count survives
    the worker process; a stand-in for a transient fault (a lost node, a full disk).
    """
    path = Path(state_dir) / f"{key}.calls"
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", encoding="utf-8") as fh:
        fh.write("x")
    calls = path.stat().st_size
    if calls <= int(fail_times):
        raise RuntimeError(f"flaky task {key}: planned failure {calls} of {fail_times}")
    return value


_BUILTINS: dict[str, Callable[..., Any]] = {
    "rollout": rollout,
    "train_run": train_run,
    "flaky": flaky,
}
