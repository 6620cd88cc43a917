"""Where sweep tasks run: a local process pool or a Ray cluster.

Both backends take a task's ``(fn, kwargs)``, run :func:`baselines.sweep.tasks.execute` in
a worker and hand back its outcome dict; an attempt whose worker died (a crashed process, a
lost Ray node) comes back as ``{"ok": False, "error": ...}`` like a task's own exception, so
the engine retries both the same way. Results travel back to the driver, which alone writes
files.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections import deque
from collections.abc import Hashable, Mapping, Sequence
from concurrent import futures
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from baselines.sweep.tasks import execute

BACKENDS = ("auto", "process", "ray")


def ray_available() -> bool:
    """Whether ``import ray`` works (the ``auv_gym[ray]`` extra)."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _error(fut: futures.Future[Any]) -> BaseException | None:
    """The future's exception; a future cancelled by a broken pool's shutdown counts as broken."""
    if fut.cancelled():
        return BrokenProcessPool("cancelled when its pool broke")
    return fut.exception()


class _Job:
    """One submitted attempt (the process backend's handle)."""

    __slots__ = ("fn", "kwargs")

    def __init__(self, fn: str, kwargs: Mapping[str, Any]) -> None:
        self.fn, self.kwargs = fn, dict(kwargs)


class ProcessBackend:
    """``concurrent.futures.ProcessPoolExecutor`` with ``workers`` spawned processes.

    At most ``workers`` attempts are in the pool at once, so each has a process. A worker
    that dies breaks the pool and every attempt in it: when only one was running, it is
    the culprit and comes back as a failure; otherwise they are rerun one at a time, alone
    in a fresh pool, so that only the one that kills its worker is charged the failure.
    """

    name = "process pool"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._ctx = multiprocessing.get_context("spawn")
        self._pool = self._new_pool()
        self._queue: deque[_Job] = deque()  # waiting for a free worker
        self._alone: deque[_Job] = deque()  # from a broken pool: to run one at a time
        self._running: dict[futures.Future[Any], _Job] = {}

    def _new_pool(self) -> futures.ProcessPoolExecutor:
        return futures.ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx)

    def submit(self, fn: str, kwargs: Mapping[str, Any]) -> Hashable:
        job = _Job(fn, kwargs)
        self._queue.append(job)
        return job

    def _start(self, job: _Job, origin: deque[_Job]) -> bool:
        """Submit ``job`` to the pool; if the pool is already broken (a worker died while
        jobs were being submitted), put ``job`` back at the front of ``origin`` and return
        ``False`` (a pool with nothing running is replaced; otherwise :meth:`wait` sees
        the broken futures and replaces it)."""
        try:
            self._running[self._pool.submit(execute, job.fn, job.kwargs)] = job
        except BrokenProcessPool:
            origin.appendleft(job)
            if not self._running:
                self._pool.shutdown(wait=True, cancel_futures=True)
                self._pool = self._new_pool()
            return False
        return True

    def _pump(self) -> None:
        if self._alone:  # isolation: one job, nothing beside it
            if not self._running:
                self._start(self._alone.popleft(), self._alone)
            return
        while self._queue and len(self._running) < self.workers:
            if not self._start(self._queue.popleft(), self._queue):
                return

    def wait(self, handles: Sequence[Hashable]) -> list[tuple[Hashable, dict[str, Any]]]:
        """Block until at least one submitted attempt is done; their ``(handle, outcome)``."""
        out: list[tuple[Hashable, dict[str, Any]]] = []
        while not out and (self._queue or self._alone or self._running):
            self._pump()
            done, _ = futures.wait(list(self._running), return_when=futures.FIRST_COMPLETED)
            if any(isinstance(_error(f), BrokenProcessPool) for f in done):
                self._pool.shutdown(wait=True, cancel_futures=True)  # settles all its futures
                self._pool = self._new_pool()
                done = set(self._running)
            broken: list[tuple[_Job, BaseException]] = []
            for fut in done:
                job = self._running.pop(fut)
                err = _error(fut)
                if err is None:
                    out.append((job, fut.result()))
                elif isinstance(err, BrokenProcessPool):
                    broken.append((job, err))
                else:  # cannot happen (execute catches); keep it a failed attempt
                    out.append((job, {"ok": False, "error": repr(err), "wall_s": None}))
            if len(broken) == 1:  # it ran alone in its pool: the culprit
                job, err = broken[0]
                error = f"worker process died: {err!r}"
                out.append((job, {"ok": False, "error": error, "wall_s": None}))
            else:
                self._alone.extend(job for job, _ in broken)
        return out

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def abort(self) -> None:
        """Stop now: terminate the workers (their running attempts are lost, and rerun by
        the next sweep) instead of waiting for them, so none outlives the driver."""
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(timeout=10)
            if proc.is_alive():
                proc.kill()
        self._pool.shutdown(wait=False, cancel_futures=True)


class RayBackend:
    """Ray tasks, ``cpus_per_task`` CPUs each, on ``ray.init(address)``.

    With ``address=None`` a local cluster of ``workers`` CPUs is started on this machine
    (and shut down by :meth:`close`); with an address (``"auto"``, ``"ray://host:10001"``,
    ``"host:6379"``) an existing cluster is joined and left running. The cluster's nodes
    must have ``auv_gym`` (and whatever the tasks' functions import) installed.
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
        self._refs: set[Any] = set()  # submitted, not yet handed back

    def submit(self, fn: str, kwargs: Mapping[str, Any]) -> Hashable:
        ref = self._remote.remote(fn, dict(kwargs))
        self._refs.add(ref)
        return ref

    def wait(self, handles: Sequence[Hashable]) -> list[tuple[Hashable, dict[str, Any]]]:
        ready, _ = self._ray.wait(list(handles), num_returns=1)
        out: list[tuple[Hashable, dict[str, Any]]] = []
        for ref in ready:
            self._refs.discard(ref)
            try:
                outcome = self._ray.get(ref)
            except Exception as exc:  # noqa: BLE001  (a lost worker or node)
                outcome = {"ok": False, "error": f"ray task failed: {exc!r}", "wall_s": None}
            out.append((ref, outcome))
        return out

    def close(self) -> None:
        if self._owns:
            self._ray.shutdown()

    def abort(self) -> None:
        """Stop now: cancel the submitted tasks (force-killing their workers), then
        :meth:`close`."""
        for ref in list(self._refs):
            with contextlib.suppress(Exception):
                self._ray.cancel(ref, force=True)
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
