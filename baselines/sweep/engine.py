"""The resumable sweep loop: run tasks on a backend, one atomic ``<key>.json`` per result.

Layout of the output folder ``out``:

- ``<key>.json``: ``{"key", "fn", "kwargs", "result", "attempts", "wall_s"}`` of each
  finished task, written atomically (:func:`auv_gym.io.write_json_atomic`) by the driver
  only, so a killed sweep leaves each result either complete or absent;
- ``failures.json``: the tasks of the latest run that failed ``1 + retries`` times, with
  their last error (``[]`` when none did);
- ``.sweep.lock``: held (``flock``) while a sweep runs, so two sweeps never share a folder.

A rerun skips every key whose file exists with the same ``fn`` and ``kwargs`` (a different
task under a finished key is an error unless ``overwrite``), deletes the temporary files a
killed run left, and runs the rest.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from auv_gym.files import read_text
from auv_gym.io import write_json_atomic
from baselines.sweep.backends import check_backend_args, make_backend
from baselines.sweep.tasks import Task, check_tasks, check_timeout

FAILURES = "failures.json"


@dataclass
class SweepReport:
    """What one :func:`run_sweep` call did, by task key."""

    out: Path
    backend: str
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    retried: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed


def result_path(out: str | os.PathLike[str], key: str) -> Path:
    return Path(out) / f"{key}.json"


def load_result(out: str | os.PathLike[str], key: str) -> Any:
    """The ``result`` field of ``<out>/<key>.json``."""
    return json.loads(read_text(result_path(out, key)))["result"]


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    with open(out / ".sweep.lock", "a+") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise ValueError(f"out: another sweep is running in {out}") from None
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _check_file(path: Path, what: str) -> None:
    """``path`` is absent or a regular file (a folder or FIFO there would break its write)."""
    if path.exists() and not path.is_file():
        raise ValueError(
            f"out: {path} exists and is not a regular file (it is {what}); move it away"
        )


def _finished(out: Path, task: Task, overwrite: bool) -> bool:
    path = result_path(out, task.key)
    _check_file(path, f"the result file of task {task.key!r}")
    if not path.is_file():
        return False
    try:
        old = json.loads(read_text(path))
        same = old["fn"] == task.fn and old["kwargs"] == task.kwargs and "result" in old
    except (OSError, ValueError, KeyError, TypeError):
        same = False
    if not same and not overwrite:
        raise ValueError(
            f"out: {path} holds another task's result (or is unreadable); rerun with "
            f"overwrite (--overwrite) to replace it, or use another out folder"
        )
    return same


def _check_tasks(
    tasks: Sequence[Task], retries: int, task_timeout: float | None, local: bool
) -> None:
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries must be an integer >= 0; got {retries!r}")
    if task_timeout is not None:
        check_timeout("task_timeout (seconds)", task_timeout)
    seen: set[str] = set()
    for t in tasks:
        if not isinstance(t, Task):
            raise TypeError(f"tasks must be Task objects; got {type(t).__name__}")
        if f"{t.key}.json" == FAILURES:
            raise ValueError(f"task key {t.key!r} is reserved (it would name {FAILURES})")
        if t.key in seen:
            raise ValueError(f"task keys must be unique; {t.key!r} appears twice")
        seen.add(t.key)
    check_tasks(tasks, local)  # the built-in task functions' keywords, before any submission


def _say(log: IO[str] | None, text: str) -> None:
    if log is not None:
        print(text, file=log, flush=True)


def run_sweep(
    tasks: Sequence[Task],
    out: str | os.PathLike[str],
    *,
    backend: str = "auto",
    workers: int | None = None,
    address: str | None = None,
    cpus_per_task: float = 1.0,
    retries: int = 2,
    overwrite: bool = False,
    log: IO[str] | None = sys.stderr,
    task_timeout: float | None = None,
) -> SweepReport:
    """Run every task not yet finished in ``out``; a line per finished attempt on ``log``.

    A failed attempt (the task raised, or its worker died) is retried up to ``retries``
    times; a task that fails every attempt goes to ``<out>/failures.json`` and the others
    go on. An attempt that runs longer than its task's ``timeout`` (else ``task_timeout``
    seconds) is killed with its process group and counts as failed. Backends:
    :func:`baselines.sweep.backends.make_backend`.
    """
    # Every argument is checked before the folder (and its lock) is created.
    _check_tasks(tasks, retries, task_timeout, local=address is None)
    check_backend_args(backend, workers, address, cpus_per_task)
    out = Path(out)
    base = out.absolute()
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise ValueError(f"out {str(out)!r}: {base} exists and is not a folder")
    if not os.access(base, os.W_OK):
        raise ValueError(f"out {str(out)!r}: {base} is not writable")
    if out.is_dir():  # a clash with another task's result, before the lock file is made
        _check_file(out / FAILURES, "the sweep's failure list")
        _check_file(out / ".sweep.lock", "the sweep's lock file")
        for t in tasks:
            _finished(out, t, overwrite)
    out.mkdir(parents=True, exist_ok=True)
    with _locked(out):
        for tmp in out.glob(".*.json.*.tmp"):  # left by a killed run's interrupted write
            tmp.unlink()
        done = {t.key for t in tasks if _finished(out, t, overwrite)}
        pending = [t for t in tasks if t.key not in done]
        report = SweepReport(out, backend, skipped=[t.key for t in tasks if t.key in done])
        if not pending:
            _say(log, f"sweep: all {len(tasks)} tasks already done in {out}")
            write_json_atomic(out / FAILURES, [])
            return report
        runner = make_backend(backend, workers, address, cpus_per_task)
        report.backend = runner.name
        _say(log, f"sweep: {len(tasks)} tasks, {len(report.skipped)} already done, "
                  f"{len(pending)} to run on {runner.name}")  # fmt: skip
        try:
            with _sigterm_raises():
                _loop(runner, pending, out, retries, report, log, len(tasks), task_timeout)
        except BaseException:  # Ctrl-C, SIGTERM, a bug: no worker may outlive the driver
            runner.abort()
            raise
        runner.close()
    return report


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """While the sweep runs, SIGTERM raises ``SystemExit(143)`` in the main thread (where
    its default would kill the driver at once and leave the pool's workers running as
    orphans, still writing into their run folders); a handler the caller installed is
    kept. Elsewhere (not the main thread) nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def _raise(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _loop(
    runner: Any,
    pending: Sequence[Task],
    out: Path,
    retries: int,
    report: SweepReport,
    log: IO[str] | None,
    n_total: int,
    task_timeout: float | None,
) -> None:
    attempts = {t.key: 0 for t in pending}
    failures: list[dict[str, Any]] = []
    write_json_atomic(out / FAILURES, failures)

    def submit(t: Task) -> Any:
        return runner.submit(t.fn, t.kwargs, task_timeout if t.timeout is None else t.timeout)

    inflight = {submit(t): t for t in pending}
    n_done = len(report.skipped)
    while inflight:
        for handle, outcome in runner.wait(list(inflight)):
            task = inflight.pop(handle)
            attempts[task.key] += 1
            n = attempts[task.key]
            wall = outcome.get("wall_s")
            if outcome.get("ok"):
                record = {**task.spec(), "result": outcome["result"], "attempts": n,
                          "wall_s": None if wall is None else round(float(wall), 6)}  # fmt: skip
                write_json_atomic(result_path(out, task.key), record)
                report.computed.append(task.key)
                n_done += 1
                _say(log, f"[{n_done}/{n_total}] {task.key}: ok"
                          f"{'' if wall is None else f' in {wall:.2f} s'} (attempt {n})")  # fmt: skip
                continue
            error = str(outcome.get("error", "unknown error"))
            last = error.strip().splitlines()[-1] if error.strip() else error
            if n <= retries:
                report.retried.append(task.key)
                _say(log, f"  {task.key}: attempt {n} failed ({last}); retrying")
                inflight[submit(task)] = task
                continue
            failures.append({**task.spec(), "attempts": n, "error": error})
            write_json_atomic(out / FAILURES, failures)
            report.failed.append(task.key)
            _say(log, f"  {task.key}: FAILED after {n} attempts ({last})")
    if failures:
        _say(log, f"sweep: {len(failures)} task(s) failed; see {out / FAILURES}")
