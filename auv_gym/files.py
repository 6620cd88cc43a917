"""Regular-file reading, exclusive locks and folder replacement (the atomic writers are in
:mod:`auv_gym.io`).

Reading: every loader opens its file with :func:`open_regular` (or :func:`read_bytes` /
:func:`read_text`): the path is checked with ``stat`` first, opened non-blocking and
checked again with ``fstat``, so a FIFO, a device or a socket is refused at once (a
``ValueError`` naming the path and its kind; a folder: ``IsADirectoryError``) instead of
blocking in ``open()`` forever.

Locking: :func:`exclusive_lock` holds ``fcntl.flock`` on ``.<name>.lock`` beside a target
for as long as a command claims it (an output folder, a manifest), waiting or refusing at
once (:class:`LockedError`); the lock file is removed on release.

Replacing a folder: :func:`replace_dir` builds the new contents in a temporary folder
beside the target and swaps it in only once complete, so that a failed write (disk full,
a file-size limit, an exception) leaves the old folder as it was.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import os
import re
import shutil
import socket
import stat
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TypeVar, cast

_T = TypeVar("_T")

#: A temporary folder of :func:`replace_dir` older than this (seconds) is stale even if
#: its writer's pid is alive (pid reuse, or a writer on another host).
STALE_DIR_SECONDS = 3600.0

_KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))  # fmt: skip


def host_tag() -> str:
    """This host's name reduced to ``[A-Za-z0-9]`` (at most 24 characters)."""
    return re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:24] or "host"


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this host (POSIX; elsewhere always ``True``)."""
    if os.name != "posix":
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. EPERM: it exists, owned by someone else
        return True
    return True


# -- regular files only -----------------------------------------------------------------------
class SpecialFileError(ValueError):
    """A path names a FIFO, a device or a socket where a regular file is expected."""


def check_regular(path: str | os.PathLike[str], mode: int) -> None:
    """Raise unless ``mode`` (an ``st_mode``) is a regular file's: ``IsADirectoryError``
    for a folder, :class:`SpecialFileError` for anything else."""
    if stat.S_ISREG(mode):
        return
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", os.fspath(path))
    kind = next((text for test, text in _KINDS if test(mode)), "not a regular file")
    raise SpecialFileError(f"{os.fspath(path)} is {kind}, not a regular file; refused")


def open_regular(path: str | os.PathLike[str]) -> io.BufferedReader:
    """``path`` opened for binary reading, only if it is a regular file (symbolic links are
    followed). ``stat`` first, then a non-blocking ``open`` and ``fstat`` (the path may
    have been swapped in between), so a FIFO never blocks. A missing file raises
    ``FileNotFoundError``; see :func:`check_regular` for the rest."""
    check_regular(path, os.stat(path).st_mode)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(path, flags)
    try:
        check_regular(path, os.fstat(fd).st_mode)
        os.set_blocking(fd, True)
        return cast(io.BufferedReader, os.fdopen(fd, "rb"))
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: str | os.PathLike[str], max_bytes: int | None = None) -> bytes:
    """The contents of the regular file ``path`` (:func:`open_regular`); a ``ValueError``
    if it holds more than ``max_bytes``."""
    with open_regular(path) as fh:
        size = os.fstat(fh.fileno()).st_size
        if max_bytes is not None and size > max_bytes:
            raise ValueError(f"{os.fspath(path)} holds {size} bytes; at most {max_bytes} expected")
        return fh.read()


def read_text(path: str | os.PathLike[str], max_bytes: int | None = None) -> str:
    """:func:`read_bytes` decoded as UTF-8; bad UTF-8 is a ``ValueError`` naming ``path``."""
    raw = read_bytes(path, max_bytes)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{os.fspath(path)} is not UTF-8 text ({exc.reason} at byte {exc.start})"
        ) from None


# -- exclusive locks --------------------------------------------------------------------------
class LockedError(BlockingIOError):
    """The target is locked by another process (:func:`exclusive_lock` with ``wait=False``);
    ``target``, ``lock`` (the lock file) and ``holder`` (its host and pid) say which."""

    def __init__(self, target: Path, lock: Path, holder: str) -> None:
        super().__init__(f"{target} is in use by another process ({holder}; lock file {lock})")
        self.target, self.lock, self.holder = target, lock, holder


def lock_path(target: str | os.PathLike[str]) -> Path:
    """The lock file of ``target``: ``.<name>.lock`` in its folder."""
    target = Path(os.path.abspath(target))
    return target.parent / f".{target.name}.lock"


def _lock_fd(lock: Path, wait: bool, target: Path) -> int:
    """An open, ``flock``-ed descriptor of the lock file that still sits at ``lock``."""
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
        except FileNotFoundError:  # the last holder removed the folder it had made
            lock.parent.mkdir(parents=True, exist_ok=True)
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip() or "unknown"
            os.close(fd)
            raise LockedError(target, lock, holder) from None
        except BaseException:
            os.close(fd)
            raise
        try:  # its last holder may have removed the file between our open and flock
            if os.path.samestat(os.fstat(fd), os.stat(lock)):
                return fd
        except FileNotFoundError:
            pass
        os.close(fd)


@contextlib.contextmanager
def exclusive_lock(target: str | os.PathLike[str], *, wait: bool = True) -> Iterator[Path]:
    """Hold an exclusive ``flock`` on :func:`lock_path` of ``target`` (its folder is
    created, and removed again on release if left empty); without ``wait``, another
    holder raises :class:`LockedError` at once. The lock file records the holder (host
    and pid) and is removed on release."""
    target = Path(os.path.abspath(target))
    lock = lock_path(target)
    made = [p for p in (lock.parent, *lock.parent.parents) if not p.exists()]
    lock.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = _lock_fd(lock, wait, target)
    except BaseException:
        _remove_empty(made)
        raise
    try:
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"host {host_tag()} pid {os.getpid()}\n".encode())
        except OSError as exc:  # disk full, file-size limit: name the lock file
            raise OSError(exc.errno, exc.strerror, str(lock)) from None
        yield lock
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)
        os.close(fd)
        _remove_empty(made)  # a command refused under the lock leaves no empty folder


def _remove_empty(folders: list[Path]) -> None:
    for folder in folders:  # deepest first
        try:
            folder.rmdir()
        except OSError:  # not empty (the command wrote there) or gone
            return


# -- folder replacement -----------------------------------------------------------------------
_STAGE_RE = re.compile(
    r"^\.stage\.(?P<host>[A-Za-z0-9]+)-(?P<pid>[0-9]+)\.[A-Za-z0-9_]{8}\.(new|old)$"
)


def _is_stage(name: str) -> bool:
    return _STAGE_RE.match(name) is not None


def _stage(folder: Path, kind: str) -> Path:
    prefix = f".stage.{host_tag()}-{os.getpid()}."
    return Path(tempfile.mkdtemp(dir=folder, prefix=prefix, suffix=f".{kind}"))


def remove_stale_stages(folder: str | os.PathLike[str], now: float | None = None) -> list[Path]:
    """Delete the ``.new`` staging folders of killed :func:`replace_dir` calls in
    ``folder`` (the writer's pid gone on this host, or older than
    :data:`STALE_DIR_SECONDS`); returns them. An ``.old`` one is never deleted: after a
    kill in the middle of a swap it holds the old contents."""
    now = time.time() if now is None else now
    removed = []
    with contextlib.suppress(OSError), os.scandir(folder) as entries:
        for entry in entries:
            m = _STAGE_RE.match(entry.name)
            if m is None or not entry.name.endswith(".new") or not entry.is_dir():
                continue
            old = now - entry.stat(follow_symlinks=False).st_mtime > STALE_DIR_SECONDS
            if old or (m["host"] == host_tag() and not pid_alive(int(m["pid"]))):
                shutil.rmtree(entry.path, ignore_errors=True)
                removed.append(Path(entry.path))
    return removed


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


@contextlib.contextmanager
def set_aside(folder: str | os.PathLike[str], owned: Callable[[str], bool]) -> Iterator[Path]:
    """Move the entries of ``folder`` for which ``owned(name)`` is true into a hidden
    ``.old`` staging folder inside it for the duration of the block. If the block
    completes they are deleted; if it raises, the owned entries it made are deleted and
    the old ones put back. Hidden lock files and staging folders are never owned."""
    folder = Path(folder)
    trash = _stage(folder, "old")
    mine = lambda n: owned(n) and not _is_stage(n) and not n.endswith(".lock")  # noqa: E731
    try:
        for name in sorted(os.listdir(folder)):
            if mine(name):
                os.rename(folder / name, trash / name)
        yield trash
    except BaseException:
        for name in os.listdir(folder):
            if mine(name):  # made by the block: the old ones are all in the trash
                _remove(folder / name)
        for name in os.listdir(trash):
            os.rename(trash / name, folder / name)
        os.rmdir(trash)
        raise
    shutil.rmtree(trash)


def replace_dir(
    target: str | os.PathLike[str],
    build: Callable[[Path], _T],
    *,
    owned: Callable[[str], bool] = lambda name: True,
) -> _T:
    """Call ``build(stage)`` on a new staging folder inside ``target`` (created if need
    be), then swap its entries in for ``target``'s owned ones; returns what ``build``
    returned.

    Until ``build`` has returned, ``target`` is untouched; if ``build`` raises (``ENOSPC``,
    ``EFBIG``, anything), the staging folder is removed and ``target`` stays as it was
    (a folder it created is removed again). Then the entries ``owned(name)`` selects, and
    those the new contents replace, go aside (:func:`set_aside`), the new entries are
    renamed into place, and the old ones deleted. Entries not owned (the user's other
    files) stay.
    """
    target = Path(target)
    created = not target.exists()
    target.mkdir(parents=True, exist_ok=True)
    remove_stale_stages(target)
    stage = _stage(target, "new")
    try:
        result = build(stage)
        names = set(os.listdir(stage))
        with set_aside(target, lambda n: n in names or owned(n)):
            for name in sorted(names):
                os.rename(stage / name, target / name)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                target.rmdir()  # only if empty
        raise
    os.rmdir(stage)
    return result
