"""Where sweep tasks run: a local process pool or a Ray cluster.

Both backends take a task's ``(fn, kwargs, timeout)``, run
:func:`baselines.sweep.tasks.execute` in a worker and hand back its outcome dict; an
attempt whose worker died (a crashed process, a lost Ray node) or that ran past its
``timeout`` (killed: the pool kills the worker's process group, Ray cancels the task with
``force``) comes back as ``{"ok": False, "error": ...}`` like a task's own exception, so
the engine retries them all the same way. Results travel back to the driver, which alone
writes files. The process pool lives in :mod:`baselines.sweep.pool`.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections import deque
from collections.abc import Hashable, Mapping, Sequence
from typing import Any

from baselines.sweep.pool import Job, ProcessBackend
from baselines.sweep.tasks import execute

BACKENDS = ("auto", "process", "ray")


def ray_available() -> bool:
    """Whether ``import ray`` works (the ``auv_gym[ray]`` extra)."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


class RayBackend:
    """Ray tasks, ``cpus_per_task`` CPUs each, on ``ray.init(address)``.

    With ``address=None`` a local cluster of ``workers`` CPUs is started on this machine
    (and shut down by :meth:`close`); with an address (``"auto"``, ``"ray://host:10001"``,
    ``"host:6379"``) an existing cluster is joined and left running. The cluster's nodes
    must have ``auv_gym`` (and whatever the tasks' functions import) installed.

    At most as many tasks as the cluster's CPUs hold (at the start) are submitted at once,
    so that a task's time limit counts from its start, not from its wait in Ray's queue; a
    task past it is cancelled with ``force`` (its worker process is killed).
    """

    name = "ray"

    def __init__(self, workers: int, address: str | None = None, cpus_per_task: float = 1.0):
        try:
            import ray
        except ImportError:
            raise ValueError(
                "backend 'ray' needs Ray: pip install 'auv_gym[ray]' (or use --backend process)"
            ) from None
        self._ray = ray
        self._owns = not ray.is_initialized()
        if self._owns:
            init: dict[str, Any] = {"include_dashboard": False, "logging_level": "WARNING"}
            if address is None:  # a new cluster, even if `ray start` left one running here
                init["num_cpus"] = workers
            ray.init(address=address or "local", **init)
        self._remote = ray.remote(num_cpus=cpus_per_task, max_retries=0)(execute)
        self.name = f"ray ({address or 'local'})"
        cpus = workers if address is None else ray.cluster_resources().get("CPU", workers)
        self.capacity = max(1, int(cpus / cpus_per_task + 1e-9))
        self._queue: deque[Job] = deque()
        self._running: dict[Any, Job] = {}  # submitted to Ray, not yet handed back

    def submit(self, fn: str, kwargs: Mapping[str, Any], timeout: float | None = None) -> Hashable:
        job = Job(fn, kwargs, timeout)
        self._queue.append(job)
        return job

    def _pump(self) -> None:
        while self._queue and len(self._running) < self.capacity:
            job = self._queue.popleft()
            self._running[self._remote.remote(job.fn, job.kwargs)] = job
            job.start()

    def _expire(self, out: list[tuple[Hashable, dict[str, Any]]]) -> None:
        now = time.monotonic()
        for ref, job in list(self._running.items()):
            if job.expired(now):
                with contextlib.suppress(Exception):
                    self._ray.cancel(ref, force=True)
                del self._running[ref]
                out.append((job, job.timed_out()))

    def wait(self, handles: Sequence[Hashable]) -> list[tuple[Hashable, dict[str, Any]]]:
        out: list[tuple[Hashable, dict[str, Any]]] = []
        while not out and (self._queue or self._running):
            self._pump()
            deadlines = [j.deadline for j in self._running.values() if j.deadline is not None]
            timeout = max(0.0, min(deadlines) - time.monotonic()) if deadlines else None
            ready, _ = self._ray.wait(list(self._running), num_returns=1, timeout=timeout)
            for ref in ready:
                job = self._running.pop(ref)
                try:
                    outcome = self._ray.get(ref)
                except Exception as exc:  # noqa: BLE001  (a lost worker or node)
                    outcome = {"ok": False, "error": f"ray task failed: {exc!r}", "wall_s": None}
                out.append((job, outcome))
            self._expire(out)
        return out

    def close(self) -> None:
        if self._owns:
            self._ray.shutdown()

    def abort(self) -> None:
        """Stop now: cancel the submitted tasks (force-killing their workers), then
        :meth:`close`."""
        for ref in list(self._running):
            with contextlib.suppress(Exception):
                self._ray.cancel(ref, force=True)
        self._running.clear()
        self.close()


def make_backend(
    backend: str = "auto",
    workers: int | None = None,
    address: str | None = None,
    cpus_per_task: float = 1.0,
) -> ProcessBackend | RayBackend:
    """The backend named ``backend``; ``"auto"`` is Ray when importable (or when
    ``address`` is given), else the process pool. ``workers`` defaults to the CPU count."""
    n = check_backend_args(backend, workers, address, cpus_per_task)
    if backend == "ray" or (backend == "auto" and (address is not None or ray_available())):
        return RayBackend(n, address, cpus_per_task)
    return ProcessBackend(n)


def check_backend_args(
    backend: str, workers: int | None, address: str | None, cpus_per_task: float
) -> int:
    """Check :func:`make_backend`'s arguments (starting nothing); the worker count."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {list(BACKENDS)}; got {backend!r}")
    n = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
    if not (isinstance(cpus_per_task, (int, float)) and cpus_per_task > 0):
        raise ValueError(f"cpus_per_task must be a number > 0; got {cpus_per_task!r}")
    if backend == "process" and address is not None:
        raise ValueError("address is a Ray cluster address: it needs backend 'ray' or 'auto'")
    return n
