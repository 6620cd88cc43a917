"""Sweep specs: tasks from a grid (a Cartesian product keyed by a template) or a JSON/YAML
file, each refused by its size before a task is built.

A spec file is ``{"tasks": [{"key", "fn", "kwargs", "timeout"}, ...]}`` and/or ``{"fn",
"grid", "key", "kwargs"}``, with an optional top-level ``timeout`` (seconds per attempt).
"""

from __future__ import annotations

import errno
import itertools
import json
import string
from collections.abc import Iterable, Mapping, Sized
from pathlib import Path
from typing import Any

from auv_gym.files import read_text
from baselines.sweep.tasks import MAX_SPEC_VALUES, MAX_TASKS, Task, check_timeout


def grid_size(grid: Mapping[str, Any]) -> int:
    """The number of points of ``grid`` (the product of its axes' lengths), computed
    arithmetically: nothing is built."""
    n = 1
    for name, axis in grid.items():
        if isinstance(axis, (str, bytes, Mapping)) or not isinstance(axis, Iterable):
            raise ValueError(f"grid: {name!r} must be a list of values; got {axis!r}")
        n *= len(axis) if isinstance(axis, Sized) else len(list(axis))
    return n


def _check_count(n: int, what: str) -> None:
    if n > MAX_TASKS:
        raise ValueError(f"{what} makes {n} tasks; at most MAX_TASKS = {MAX_TASKS} per sweep")


def _allowed(names: list[str]) -> str:
    return ", ".join(f"{{{n}}}" for n in names) or "none (the grid is empty)"


def _check_template(key: Any, names: list[str]) -> None:
    """``key`` is a ``str.format`` template whose fields are plain grid names."""
    allowed = _allowed(names)
    if not isinstance(key, str):
        raise ValueError(f"key must be a str.format template; got {key!r}")
    try:
        fields = [f for _, f, _, _ in string.Formatter().parse(key) if f is not None]
    except ValueError as exc:
        raise ValueError(f"key template {key!r}: {exc}; allowed fields: {allowed}") from None
    for f in fields:
        if f not in names:
            raise ValueError(
                f"key template {key!r} names {{{f}}}, which is not in the grid "
                f"(no attribute, index or positional fields); allowed fields: {allowed}"
            )


def grid_tasks(
    fn: str,
    grid: Mapping[str, Iterable[Any]],
    key: str,
    kwargs: Mapping[str, Any] | None = None,
    timeout: float | None = None,
) -> list[Task]:
    """The Cartesian product of ``grid`` (name -> values), each point merged into ``kwargs``.

    ``key`` is a ``str.format`` template over the grid names, e.g. ``"{algo}-{preset}-s{seed}"``
    (plain names only). A grid of more than :data:`MAX_TASKS` points is refused by its size.
    """
    if not isinstance(grid, Mapping):
        raise ValueError(f"grid must map names to lists of values; got {type(grid).__name__}")
    if kwargs is not None and not isinstance(kwargs, Mapping):
        raise ValueError(f"kwargs must be a mapping of argument names; got {kwargs!r}")
    _check_count(grid_size(grid), "grid")
    names = list(grid)
    _check_template(key, names)
    values = [list(grid[n]) for n in names]
    tasks = []
    for point in itertools.product(*values):
        combo = dict(zip(names, point, strict=True))
        try:
            name = key.format(**combo)
        except (KeyError, IndexError, AttributeError, TypeError, ValueError) as exc:
            raise ValueError(f"key template {key!r} cannot format {combo}: {exc}; "
                             f"allowed fields: {_allowed(names)}") from None  # fmt: skip
        tasks.append(Task(name, fn, {**dict(kwargs or {}), **combo}, timeout))
    return tasks


def _expanded_size(data: Any, cap: int) -> int:
    """The number of JSON values in ``data`` counted as if written out (a YAML alias
    counts each time it is used), stopping once past ``cap``."""
    memo: dict[int, int] = {}

    def size(x: Any) -> int:
        if not isinstance(x, (list, tuple, dict)):
            return 1
        if id(x) not in memo:
            items = list(x.items()) if isinstance(x, dict) else x
            n = 1
            for item in items:
                n += size(item)
                if n > cap:
                    break
            memo[id(x)] = n
        return memo[id(x)]

    return size(data)


def _check_spec_size(spec: Mapping[str, Any]) -> None:
    """Refuse a spec by its size before a task is built: the task count, and the values
    its tasks' keywords would hold written out."""
    grid = spec.get("grid")
    n_grid = grid_size(grid) if "grid" in spec and isinstance(grid, Mapping) else 0
    listed = spec.get("tasks") or []
    n_listed = len(listed) if isinstance(listed, Sized) else 0
    _check_count(n_grid + n_listed, "the spec ('tasks' and 'grid')")
    per_point = _expanded_size(spec.get("kwargs"), MAX_SPEC_VALUES) + len(grid or ())
    total = n_grid * per_point + _expanded_size(listed, MAX_SPEC_VALUES)
    if total > MAX_SPEC_VALUES:
        raise ValueError(
            f"the spec's tasks would hold {total} or more keyword values written out (YAML "
            f"aliases count each time they are used); at most {MAX_SPEC_VALUES}"
        )


def _spec_task(i: int, item: Any, timeout: float | None) -> Task:
    if not isinstance(item, Mapping) or not {"key", "fn"} <= set(item):
        raise ValueError(f"sweep spec: tasks[{i}] must have 'key' and 'fn'; got {item!r}")
    unknown = set(item) - {"key", "fn", "kwargs", "timeout"}
    if unknown:
        raise ValueError(f"sweep spec: tasks[{i}]: unknown fields {sorted(unknown)}; "
                         "allowed: key, fn, kwargs, timeout")  # fmt: skip
    kwargs = item.get("kwargs") or {}
    if not isinstance(kwargs, Mapping):
        raise ValueError(
            f"sweep spec: tasks[{i}] ({item['key']!r}): kwargs must be a mapping of "
            f"argument names to values; got {kwargs!r}"
        )
    return Task(item["key"], item["fn"], dict(kwargs), item.get("timeout", timeout))


def tasks_from_spec(spec: Mapping[str, Any]) -> list[Task]:
    """Tasks from a spec mapping (a sweep file's contents).

    ``{"tasks": [{"key", "fn", "kwargs", "timeout"}, ...]}`` lists tasks; ``{"fn", "grid",
    "key", "kwargs"}`` adds the grid's (:func:`grid_tasks`). Both may be present. A
    top-level ``timeout`` (seconds per attempt) applies to every task without its own.
    The spec is refused by its size (:data:`MAX_TASKS`, :data:`MAX_SPEC_VALUES`) before
    any task is built.
    """
    if not isinstance(spec, Mapping):
        raise ValueError(f"a sweep spec must be a mapping; got {type(spec).__name__}")
    unknown = set(spec) - {"tasks", "fn", "grid", "key", "kwargs", "timeout"}
    if unknown:
        raise ValueError(f"sweep spec: unknown fields {sorted(unknown)}; allowed: "
                         "tasks, fn, grid, key, kwargs, timeout")  # fmt: skip
    try:
        _check_spec_size(spec)
        timeout = None if spec.get("timeout") is None else check_timeout("timeout", spec["timeout"])
    except (ValueError, TypeError) as exc:
        raise ValueError(f"sweep spec: {exc}") from None
    listed = spec.get("tasks") or []
    if not isinstance(listed, list):
        raise ValueError(f"sweep spec: tasks must be a list of tasks; got {listed!r}")
    tasks = [_spec_task(i, item, timeout) for i, item in enumerate(listed)]
    if "grid" in spec:
        if "fn" not in spec or "key" not in spec:
            raise ValueError("sweep spec: a 'grid' needs 'fn' and a 'key' template")
        try:
            tasks += grid_tasks(spec["fn"], spec["grid"], spec["key"], spec.get("kwargs"), timeout)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"sweep spec: {exc}") from None
    if not tasks:
        raise ValueError("sweep spec: no tasks (give 'tasks' or 'fn' + 'grid' + 'key')")
    return tasks


def load_spec(path: str | Path, name: str = "spec") -> list[Task]:
    """Tasks from a JSON or YAML sweep file (:func:`tasks_from_spec`); every refusal is a
    ``ValueError`` naming ``name`` (the CLI passes ``"--spec"``) and the path."""
    import yaml

    path = Path(path)
    if not path.exists():  # a folder or a FIFO: refused by read_text, naming what it is
        raise ValueError(f"{name} must be an existing JSON/YAML file; got {str(path)!r}")
    try:
        text = read_text(path)  # a regular file only (stat, non-blocking open, fstat)
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
        return tasks_from_spec(data)
    except RecursionError:
        raise ValueError(f"{name} {str(path)!r}: nested too deeply") from None
    except OSError as exc:  # a folder, no read permission: the OS reason, and which argument
        code = errno.errorcode.get(exc.errno or 0)
        reason = f"{exc.strerror} [{code}]" if exc.strerror and code else str(exc)
        raise ValueError(f"{name} {str(path)!r}: {reason}") from None
    except (ValueError, TypeError, yaml.YAMLError) as exc:
        raise ValueError(f"{name} {str(path)!r}: {' '.join(str(exc).split())}") from None


def train_tasks(
    seeds: Iterable[int],
    algos: Iterable[str],
    presets: Iterable[str],
    **options: Any,
) -> list[Task]:
    """Seeds x algorithms x presets runs of :func:`train_run`, keyed ``<algo>-<preset>-s<seed>``."""
    grid: dict[str, list[Any]] = {
        "algo": list(algos),
        "preset": list(presets),
        "seed": [int(s) for s in seeds],
    }
    return grid_tasks("baselines.sweep.tasks:train_run", grid, "{algo}-{preset}-s{seed}", options)
