"""Where sweep tasks run: a local process pool or a Ray cluster.

Both backends take a task's ``(fn, kwargs)``, run :func:`baselines.sweep.tasks.execute` in
a worker and hand back its outcome dict; an attempt whose worker died (a crashed process, a
lost Ray node) comes back as ``{"ok": False, "error": ...}`` like a task's own exception, so
the engine retries both the same way. Results travel back to the driver, which alone writes
files.
"""

from __future__ import annotations

import multiprocessing
import os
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


class ProcessBackend:
    """``concurrent.futures.ProcessPoolExecutor`` with ``workers`` spawned processes.

    A worker that dies breaks the pool; the attempts it held come back as failures and a
    fresh pool takes the next submissions.
    """

    name = "process pool"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._ctx = multiprocessing.get_context("spawn")
        self._pool = self._new_pool()

    def _new_pool(self) -> futures.ProcessPoolExecutor:
        return futures.ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx)

    def submit(self, fn: str, kwargs: Mapping[str, Any]) -> Hashable:
        try:
            return self._pool.submit(execute, fn, dict(kwargs))
        except BrokenProcessPool:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            return self._pool.submit(execute, fn, dict(kwargs))

    def wait(self, handles: Sequence[Hashable]) -> list[tuple[Hashable, dict[str, Any]]]:
        """Block until at least one of ``handles`` is done; their ``(handle, outcome)``."""
        done, _ = futures.wait(handles, return_when=futures.FIRST_COMPLETED)  # type: ignore[arg-type]
        out: list[tuple[Hashable, dict[str, Any]]] = []
        for fut in done:
            try:
                outcome = fut.result()
            except Exception as exc:  # noqa: BLE001  (a dead worker is a failed attempt)
                outcome = {"ok": False, "error": f"worker failed: {exc!r}", "wall_s": None}
            out.append((fut, outcome))
        return out

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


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
            if address is None:
                init["num_cpus"] = workers
            ray.init(address=address, **init)
        self._remote = ray.remote(num_cpus=cpus_per_task, max_retries=0)(execute)
        self.name = f"ray ({address or 'local'})"

    def submit(self, fn: str, kwargs: Mapping[str, Any]) -> Hashable:
        return self._remote.remote(fn, dict(kwargs))

    def wait(self, handles: Sequence[Hashable]) -> list[tuple[Hashable, dict[str, Any]]]:
        ready, _ = self._ray.wait(list(handles), num_returns=1)
        out: list[tuple[Hashable, dict[str, Any]]] = []
        for ref in ready:
            try:
                outcome = self._ray.get(ref)
            except Exception as exc:  # noqa: BLE001  (a lost worker or node)
                outcome = {"ok": False, "error": f"ray task failed: {exc!r}", "wall_s": None}
            out.append((ref, outcome))
        return out

    def close(self) -> None:
        if self._owns:
            self._ray.shutdown()


def make_backend(
    backend: str = "auto",
    workers: int | None = None,
    address: str | None = None,
    cpus_per_task: float = 1.0,
) -> ProcessBackend | RayBackend:
    """The backend named ``backend``; ``"auto"`` is Ray when importable (or when
    ``address`` is given), else the process pool. ``workers`` defaults to the CPU count."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {list(BACKENDS)}; got {backend!r}")
    n = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
    if not (isinstance(cpus_per_task, (int, float)) and cpus_per_task > 0):
        raise ValueError(f"cpus_per_task must be a number > 0; got {cpus_per_task!r}")
    if backend == "process" and address is not None:
        raise ValueError("address is a Ray cluster address: it needs backend 'ray' or 'auto'")
    if backend == "ray" or (backend == "auto" and (address is not None or ray_available())):
        return RayBackend(n, address, cpus_per_task)
    return ProcessBackend(n)
