"""Atomic file writing.

Writing: a result is either the old file or the complete new one. The data go to a
temporary file beside the target, named ``.<name>.<host>-<pid>.<random>.tmp``, which is
renamed into place once complete. A writer killed before the rename (``kill -9``, power
loss) leaves its temporary file behind; every later write into the same folder removes
such leftovers of this exact pattern (:func:`remove_stale_temp_files`): those whose writer
process on this host is gone, and any older than :data:`STALE_TEMP_SECONDS`. Temporary
files therefore cannot accumulate.

Guarded ``.npz`` reading and the file checksums are in :mod:`auv_gym.npz_archive`.

Regular files only, exclusive locks and folder replacement: :mod:`auv_gym.files`.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from auv_gym.files import host_tag, pid_alive

#: A temporary file older than this (seconds) is stale even if its writer's pid is alive
#: (pid reuse, or a writer on another host sharing the folder).
STALE_TEMP_SECONDS = 3600.0


_TEMP_RE = re.compile(r"^\..+\.(?P<host>[A-Za-z0-9]+)-(?P<pid>[0-9]+)\.[A-Za-z0-9_]{8}\.tmp$")


def remove_stale_temp_files(folder: str | os.PathLike[str], now: float | None = None) -> list[Path]:
    """Delete leftover temporary files of :func:`write_atomic` in ``folder``; returns them.

    Only names matching ``.<name>.<host>-<pid>.<8 random characters>.tmp`` are touched, and
    one is deleted when its ``host`` is this host and process ``pid`` no longer exists, or
    when it was last modified more than :data:`STALE_TEMP_SECONDS` ago. A live writer's
    file is never removed (on this host; on another host sharing the folder, only after
    that age).
    """
    now = time.time() if now is None else now
    host = host_tag()
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _TEMP_RE.match(entry.name)
        if m is None:
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            old = now - entry.stat(follow_symlinks=False).st_mtime > STALE_TEMP_SECONDS
            dead = m["host"] == host and not pid_alive(int(m["pid"]))
            if old or dead:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:  # removed meanwhile by another writer, or not ours to remove
            continue
    return removed


def write_atomic(path: str | os.PathLike[str], write: Callable[[IO[bytes]], Any]) -> Path:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it into place.

    Stale temporary files of earlier, killed writers in the same folder are removed
    first (:func:`remove_stale_temp_files`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temp_files(path.parent)
    prefix = f".{path.name}.{host_tag()}-{os.getpid()}."
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename is None and exc.errno is not None:
            # e.g. ENOSPC or EFBIG from a write: name the file it was for
            raise OSError(exc.errno, exc.strerror, os.fspath(path)) from exc
        raise
    return path


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_atomic(path, lambda fh: fh.write(text.encode("utf-8")))


def write_json_atomic(path: str | os.PathLike[str], obj: Any, indent: int = 2) -> Path:
    """Write ``obj`` as JSON to ``path`` atomically."""
    return write_text_atomic(path, json.dumps(obj, indent=indent, sort_keys=False) + "\n")
