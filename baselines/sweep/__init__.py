"""Resumable sweeps of training runs and generic tasks, on a process pool or a Ray cluster.

A task is ``(key, "module:function", JSON-able kwargs) -> JSON-able result``
(:class:`Task`); :func:`run_sweep` runs a list of them and writes each result atomically to
``<out>/<key>.json``, so a rerun skips what is done. A failed task is retried and, if it
keeps failing, listed in ``<out>/failures.json`` while the others go on.

What scales: tasks are independent, so independent solves (one per mission and leg) spread
over every CPU of a cluster; a training run is one task, one process (``torch_threads``
threads), so a training sweep scales with the number of runs, not within one.

Backends (:func:`make_backend`): Ray (``pip install 'auv_gym[ray]'``) on a local cluster
started for the sweep, or an existing one with ``address``; a ``concurrent.futures``
process pool otherwise. Command line: ``auv-gym sweep`` (:mod:`baselines.cli.sweep`).
"""

from baselines.sweep.backends import (
    BACKENDS,
    ProcessBackend,
    RayBackend,
    make_backend,
    ray_available,
)
from baselines.sweep.engine import FAILURES, SweepReport, load_result, result_path, run_sweep
from baselines.sweep.spec import grid_tasks, load_spec, tasks_from_spec, train_tasks
from baselines.sweep.tasks import MAX_TASKS, Task, execute, resolve

__all__ = [
    "BACKENDS",
    "FAILURES",
    "MAX_TASKS",
    "ProcessBackend",
    "RayBackend",
    "SweepReport",
    "Task",
    "execute",
    "grid_tasks",
    "load_result",
    "load_spec",
    "make_backend",
    "ray_available",
    "resolve",
    "result_path",
    "run_sweep",
    "tasks_from_spec",
    "train_tasks",
]
