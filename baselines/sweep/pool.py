"""The process-pool backend: ``workers`` spawned processes that die with their driver.

Each worker is a process-group leader running one attempt at a time (:func:`_serve`), fed
through its own pipe. The driver watches each pipe and each process: a result comes back
on the pipe; a worker that dies is charged to the one attempt it ran (and replaced); an
attempt past its time limit is killed with the worker's whole process group (the task's
own subprocesses too) and comes back as a failed attempt. Nobody else's attempt is lost.

A worker dies with its driver, even one killed by SIGKILL: on Linux the kernel sends it
SIGTERM when the driver dies (``prctl(PR_SET_PDEATHSIG)``), and everywhere a watchdog
thread notices the parent pid change; either kills the worker's process group.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Hashable, Mapping, Sequence
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as wait_any
from typing import Any

from baselines.sweep.tasks import execute

#: Seconds between two looks of a worker's watchdog at its parent pid.
WATCHDOG_PERIOD = 0.2
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
#: A worker's word that it has begun an attempt (after its own start-up).
STARTED = "started"


class Job:
    """One submitted attempt (the backends' handle): the task's function, keywords and
    time limit, and once started (:meth:`start`) its deadline (``time.monotonic()``)."""

    __slots__ = ("deadline", "fn", "kwargs", "timeout")

    def __init__(self, fn: str, kwargs: Mapping[str, Any], timeout: float | None) -> None:
        self.fn, self.kwargs, self.timeout = fn, dict(kwargs), timeout
        self.deadline: float | None = None

    def start(self) -> None:
        self.deadline = None if self.timeout is None else time.monotonic() + self.timeout

    def expired(self, now: float) -> bool:
        return self.deadline is not None and now >= self.deadline

    def timed_out(self) -> dict[str, Any]:
        """The outcome of an attempt killed at its time limit."""
        error = f"timed out after {self.timeout:g} s (killed with its process group)"
        return {"ok": False, "error": error, "wall_s": self.timeout}


# ------------------------------------------------------------------------------ worker side
def _kill_own_group(*_: Any) -> None:
    """Kill this worker's process group (itself and the task's subprocesses), then exit."""
    if hasattr(os, "killpg") and os.getpgrp() == os.getpid():  # never the driver's group
        os.killpg(os.getpid(), signal.SIGKILL)
    os._exit(1)


def set_parent_death_signal(signum: int) -> bool:
    """``prctl(PR_SET_PDEATHSIG, signum)`` (Linux): the kernel sends ``signum`` to this
    process when its parent dies. ``False`` where that is not available."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(signum), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(WATCHDOG_PERIOD)
    _kill_own_group()


def bind_to_parent(parent: int) -> None:
    """Make this process die with ``parent``: lead a new process group, kill that group on
    SIGTERM, arm the parent-death signal and start the parent-pid watchdog."""
    if hasattr(os, "setpgid"):
        with contextlib.suppress(OSError):
            os.setpgid(0, 0)
    signal.signal(signal.SIGTERM, _kill_own_group)
    set_parent_death_signal(signal.SIGTERM)
    if os.getppid() != parent:  # the driver died before the signal was armed
        _kill_own_group()
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="sweep-parent-watchdog").start()  # fmt: skip


def _serve(conn: Connection, parent: int) -> None:
    """A worker: run each ``(fn, kwargs)`` received, send back its outcome; stop on ``None``."""
    bind_to_parent(parent)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        conn.send(STARTED)  # the attempt's time limit counts from here
        conn.send(execute(*msg))


# ------------------------------------------------------------------------------ driver side
class _Worker:
    __slots__ = ("conn", "job", "proc")

    def __init__(self, proc: Any, conn: Connection) -> None:
        self.proc, self.conn = proc, conn
        self.job: Job | None = None

    def kill(self) -> None:
        """SIGKILL the worker's process group (and the worker), reap it, close its pipe."""
        if self.proc.pid is not None and hasattr(os, "killpg"):
            with contextlib.suppress(OSError):
                os.killpg(self.proc.pid, signal.SIGKILL)
        with contextlib.suppress(OSError, ValueError):
            self.proc.kill()
        self.proc.join(timeout=10)
        self.conn.close()

    def died(self) -> dict[str, Any]:
        self.proc.join(timeout=10)
        code = self.proc.exitcode
        how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
        return {"ok": False, "error": f"worker process died ({how})", "wall_s": None}


class ProcessBackend:
    """``workers`` spawned worker processes, one attempt each at a time (module docstring).

    An attempt whose worker dies, or that runs past its ``timeout``, comes back as a failed
    attempt (``{"ok": False, "error": ...}``); the worker is replaced on demand.
    """

    name = "process pool"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._ctx = multiprocessing.get_context("spawn")
        self._idle: list[_Worker] = []
        self._busy: list[_Worker] = []
        self._queue: deque[Job] = deque()

    def _spawn(self) -> _Worker:
        here, there = self._ctx.Pipe()
        proc = self._ctx.Process(target=_serve, args=(there, os.getpid()), name="sweep-worker")
        proc.start()
        there.close()
        if proc.pid is not None and hasattr(os, "setpgid"):  # the worker does it too
            with contextlib.suppress(OSError):
                os.setpgid(proc.pid, proc.pid)
        return _Worker(proc, here)

    def submit(self, fn: str, kwargs: Mapping[str, Any], timeout: float | None = None) -> Hashable:
        job = Job(fn, kwargs, timeout)
        self._queue.append(job)
        return job

    def _pump(self, out: list[tuple[Hashable, dict[str, Any]]]) -> None:
        """Hand queued attempts to idle (or new) workers; a worker found dead is replaced,
        one that dies as it is handed an attempt is charged to that attempt."""
        while self._queue and (self._idle or len(self._busy) < self.workers):
            worker = self._idle.pop() if self._idle else self._spawn()
            if not worker.proc.is_alive():
                worker.kill()
                continue
            job = self._queue.popleft()
            try:
                worker.conn.send((job.fn, job.kwargs))
            except OSError:
                out.append((job, worker.died()))
                worker.kill()
                continue
            worker.job = job
            self._busy.append(worker)

    def _collect(self, worker: _Worker, ready: set[Any], now: float) -> dict[str, Any] | None:
        """The outcome of ``worker`` 's attempt if it is over (result, death, time limit).
        The time limit counts from the worker's :data:`STARTED`, not from its start-up."""
        job = worker.job
        assert job is not None
        dead = worker.proc.sentinel in ready
        if worker.conn in ready or dead:
            try:
                while worker.conn.poll():
                    msg = worker.conn.recv()
                    if msg == STARTED:
                        job.start()
                        continue
                    if dead:  # it sent its result, then died
                        worker.kill()
                    else:
                        self._idle.append(worker)
                    return dict(msg)
            except (EOFError, OSError):
                dead = True
        if dead:
            outcome = worker.died()
            worker.kill()
            return outcome
        if job.expired(now):
            worker.kill()
            return job.timed_out()
        return None

    def wait(self, handles: Sequence[Hashable]) -> list[tuple[Hashable, dict[str, Any]]]:
        """Block until at least one submitted attempt is done; their ``(handle, outcome)``."""
        out: list[tuple[Hashable, dict[str, Any]]] = []
        while not out and (self._queue or self._busy):
            self._pump(out)
            if not self._busy:
                continue
            deadlines = [w.job.deadline for w in self._busy if w.job and w.job.deadline]
            timeout = max(0.0, min(deadlines) - time.monotonic()) if deadlines else None
            waitables = [w.conn for w in self._busy] + [w.proc.sentinel for w in self._busy]
            ready = set(wait_any(waitables, timeout))
            now, busy, self._busy = time.monotonic(), self._busy, []
            for worker in busy:
                job = worker.job
                outcome = self._collect(worker, ready, now)
                if outcome is None:
                    self._busy.append(worker)
                else:
                    worker.job = None
                    out.append((job, outcome))
        return out

    def close(self) -> None:
        """Stop the idle workers (each finishes its loop); kill any still busy."""
        for worker in self._idle:
            with contextlib.suppress(OSError):
                worker.conn.send(None)
        for worker in self._idle:
            worker.proc.join(timeout=10)
            worker.kill()
        for worker in self._busy:
            worker.kill()
        self._idle, self._busy = [], []

    def abort(self) -> None:
        """Stop now: kill every worker with its process group (their running attempts are
        lost, and rerun by the next sweep), so none outlives the driver."""
        for worker in [*self._busy, *self._idle]:
            worker.kill()
        self._idle, self._busy = [], []
