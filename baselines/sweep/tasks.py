"""Sweep tasks: a key, a callable named ``"module:function"`` and JSON-able keywords.

A :class:`Task` is data, so it travels to a process-pool worker or a Ray node as plain
JSON; the worker imports the function by name (:func:`resolve`) and calls it with the
keywords (:func:`execute`). A task's result must be JSON-able; it is returned exactly as
``json.loads(json.dumps(result))``, so every backend hands the driver the same values.

Built-in task functions (the sweep's own; others plug in theirs by name):

- :func:`rollout`: a short seeded episode sequence of ``AUVWaypoint-v0`` under a
  proportional steering law, a cheap deterministic task;
- :func:`train_run`: one training run of :func:`baselines.train.train` (PPO, SAC or TD3);
- :func:`flaky`: fails its first attempts, then succeeds (retries and fault handling).
"""

from __future__ import annotations

import importlib
import itertools
import json
import re
import time
import traceback
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Keys name result files ``<key>.json``: letters, digits, ``. _ = + -``, no leading dot.
KEY_PATTERN = re.compile(r"[A-Za-z0-9_=+\-][A-Za-z0-9._=+\-]{0,199}")


@dataclass(frozen=True)
class Task:
    """One unit of work: ``resolve(fn)(**kwargs)`` whose JSON result goes to ``<key>.json``."""

    key: str
    fn: str
    kwargs: dict[str, Any] = field(default_factory=dict)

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
        except (TypeError, ValueError) as exc:
            raise TypeError(f"task {self.key}: kwargs must be JSON-able ({exc})") from None
        object.__setattr__(self, "kwargs", plain)

    def spec(self) -> dict[str, Any]:
        """The task as JSON: ``{"key", "fn", "kwargs"}``."""
        return {"key": self.key, "fn": self.fn, "kwargs": self.kwargs}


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


def grid_tasks(
    fn: str,
    grid: Mapping[str, Iterable[Any]],
    key: str,
    kwargs: Mapping[str, Any] | None = None,
) -> list[Task]:
    """The Cartesian product of ``grid`` (name -> values), each point merged into ``kwargs``.

    ``key`` is a ``str.format`` template over the grid names, e.g. ``"{algo}-{setting}-s{seed}"``.
    """
    if not isinstance(grid, Mapping):
        raise ValueError(f"grid must map names to lists of values; got {type(grid).__name__}")
    if kwargs is not None and not isinstance(kwargs, Mapping):
        raise ValueError(f"kwargs must be a mapping of argument names; got {kwargs!r}")
    names = list(grid)
    bad = [n for n in names if isinstance(grid[n], (str, bytes, Mapping))
           or not isinstance(grid[n], Iterable)]  # fmt: skip
    if bad:
        raise ValueError(f"grid: {bad[0]!r} must be a list of values; got {grid[bad[0]]!r}")
    values = [list(grid[n]) for n in names]
    tasks = []
    for point in itertools.product(*values):
        combo = dict(zip(names, point, strict=True))
        try:
            name = key.format(**combo)
        except (KeyError, IndexError) as exc:
            raise ValueError(f"key template {key!r} names {exc} which is not in the grid") from None
        tasks.append(Task(name, fn, {**dict(kwargs or {}), **combo}))
    return tasks


def tasks_from_spec(spec: Mapping[str, Any]) -> list[Task]:
    """Tasks from a spec mapping (a sweep file's contents).

    ``{"tasks": [{"key", "fn", "kwargs"}, ...]}`` lists tasks; ``{"fn", "grid", "key",
    "kwargs"}`` adds the grid's (:func:`grid_tasks`). Both may be present.
    """
    if not isinstance(spec, Mapping):
        raise ValueError(f"a sweep spec must be a mapping; got {type(spec).__name__}")
    unknown = set(spec) - {"tasks", "fn", "grid", "key", "kwargs"}
    if unknown:
        raise ValueError(f"sweep spec: unknown fields {sorted(unknown)}; allowed: "
                         "tasks, fn, grid, key, kwargs")  # fmt: skip
    tasks = []
    for i, item in enumerate(spec.get("tasks") or []):
        if not isinstance(item, Mapping) or not {"key", "fn"} <= set(item):
            raise ValueError(f"sweep spec: tasks[{i}] must have 'key' and 'fn'; got {item!r}")
        kwargs = item.get("kwargs") or {}
        if not isinstance(kwargs, Mapping):
            raise ValueError(
                f"sweep spec: tasks[{i}] ({item['key']!r}): kwargs must be a mapping of "
                f"argument names to values; got {kwargs!r}"
            )
        tasks.append(Task(item["key"], item["fn"], dict(kwargs)))
    if "grid" in spec:
        if "fn" not in spec or "key" not in spec:
            raise ValueError("sweep spec: a 'grid' needs 'fn' and a 'key' template")
        try:
            tasks += grid_tasks(spec["fn"], spec["grid"], spec["key"], spec.get("kwargs"))
        except (ValueError, TypeError) as exc:
            raise ValueError(f"sweep spec: {exc}") from None
    if not tasks:
        raise ValueError("sweep spec: no tasks (give 'tasks' or 'fn' + 'grid' + 'key')")
    return tasks


def load_spec(path: str | Path) -> list[Task]:
    """Tasks from a JSON or YAML sweep file (:func:`tasks_from_spec`)."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"spec must be an existing JSON/YAML file; got {str(path)!r}")
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh) if path.suffix == ".json" else yaml.safe_load(fh)
        return tasks_from_spec(data)
    except (ValueError, TypeError, yaml.YAMLError) as exc:
        raise ValueError(f"spec {str(path)!r}: {' '.join(str(exc).split())}") from None


def train_tasks(
    seeds: Iterable[int],
    algos: Iterable[str],
    settings: Iterable[str],
    **options: Any,
) -> list[Task]:
    """Seeds x algorithms x settings runs of :func:`train_run`, keyed ``<algo>-<setting>-s<seed>``."""
    grid: dict[str, list[Any]] = {
        "algo": list(algos),
        "setting": list(settings),
        "seed": [int(s) for s in seeds],
    }
    return grid_tasks(f"{__name__}:train_run", grid, "{algo}-{setting}-s{seed}", options)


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

    import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)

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


def train_run(
    setting: str,
    seed: int,
    algo: str = "ppo",
    total_timesteps: int = 0,
    runs_dir: str = "runs",
    run_name: str = "",
    **options: Any,
) -> dict[str, Any]:
    """One run of :func:`baselines.train.train` (one process, ``torch_threads`` threads).

    ``options`` are further :class:`baselines.train.TrainArgs` fields. The run is written
    under ``<runs_dir>/<run_name or algo-setting-s<seed>>/`` on the worker's machine; the
    task's result is the run's record (steps, wall time, evaluation summary, paths).
    """
    import dataclasses

    from baselines.train import TrainArgs, train
    from baselines.training.hyperparams import ALGOS

    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}; got {algo!r}")
    fields = {f.name for f in dataclasses.fields(TrainArgs)}
    options["algo"] = algo
    unknown = set(options) - fields
    if unknown:
        raise ValueError(f"train_run: unknown TrainArgs fields {sorted(unknown)}")
    options.setdefault("progress_bar", False)
    args = TrainArgs(
        setting=setting, seed=int(seed), total_timesteps=int(total_timesteps),
        runs_dir=runs_dir, run_name=run_name or f"{algo}-{setting}-s{seed}", **options,
    )  # fmt: skip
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
