"""Atomic file writing and guarded ``.npz`` reading.

Writing: a result is either the old file or the complete new one. The data go to a
temporary file beside the target, named ``.<name>.<host>-<pid>.<random>.tmp``, which is
renamed into place once complete. A writer killed before the rename (``kill -9``, power
loss) leaves its temporary file behind; every later write into the same folder removes
such leftovers of this exact pattern (:func:`remove_stale_temp_files`): those whose writer
process on this host is gone, and any older than :data:`STALE_TEMP_SECONDS`. Temporary
files therefore cannot accumulate.

Reading: :class:`NpzArchive` opens an ``.npz`` archive written by ``np.savez`` /
``np.savez_compressed`` (``allow_pickle=False``) and reads a member only after its
``.npy`` header has been checked -- the shape and dtype against what the caller expects,
and the implied byte count against the size the zip directory records -- so a damaged
header cannot make it allocate an absurd array. Every kind of damage (bad zip structure,
corrupt compressed data, a CRC mismatch, a truncated file, a non-``.npy`` member, an
object dtype) raises :class:`ArchiveError`, which the file loaders turn into one
``ValueError`` naming the file.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import socket
import tempfile
import time
import zipfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import IO, Any, NamedTuple, ParamSpec, TypeVar

import numpy as np

#: A temporary file older than this (seconds) is stale even if its writer's pid is alive
#: (pid reuse, or a writer on another host sharing the folder).
STALE_TEMP_SECONDS = 3600.0


def _host_tag() -> str:
    """This host's name reduced to ``[A-Za-z0-9]`` (at most 24 characters)."""
    return re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:24] or "host"


_TEMP_RE = re.compile(r"^\..+\.(?P<host>[A-Za-z0-9]+)-(?P<pid>[0-9]+)\.[A-Za-z0-9_]{8}\.tmp$")


def _pid_alive(pid: int) -> bool:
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


def remove_stale_temp_files(folder: str | os.PathLike[str], now: float | None = None) -> list[Path]:
    """Delete leftover temporary files of :func:`write_atomic` in ``folder``; returns them.

    Only names matching ``.<name>.<host>-<pid>.<8 random characters>.tmp`` are touched, and
    one is deleted when its ``host`` is this host and process ``pid`` no longer exists, or
    when it was last modified more than :data:`STALE_TEMP_SECONDS` ago. A live writer's
    file is never removed (on this host; on another host sharing the folder, only after
    that age).
    """
    now = time.time() if now is None else now
    host = _host_tag()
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
            dead = m["host"] == host and not _pid_alive(int(m["pid"]))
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
    prefix = f".{path.name}.{_host_tag()}-{os.getpid()}."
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
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_atomic(path, lambda fh: fh.write(text.encode("utf-8")))


def write_json_atomic(path: str | os.PathLike[str], obj: Any, indent: int = 2) -> Path:
    """Write ``obj`` as JSON to ``path`` atomically."""
    return write_text_atomic(path, json.dumps(obj, indent=indent, sort_keys=False) + "\n")


# -- guarded .npz reading ---------------------------------------------------------------------
class ArchiveError(Exception):
    """A damaged or unexpected ``.npz`` archive; the message says what, not which file."""


class NpyHeader(NamedTuple):
    """The ``.npy`` header of one archive member: ``shape``, ``dtype``, Fortran order."""

    shape: tuple[int, ...]
    dtype: np.dtype[Any]
    fortran_order: bool

    @property
    def size(self) -> int:
        return math.prod(self.shape)


#: Upper bound of the deflate compression ratio (about 1032:1), with some slack: a
#: member cannot honestly decompress to more than this many times its compressed size.
_MAX_DEFLATE_RATIO = 1100

#: Largest ``.npy`` header accepted (numpy's own default limit).
_MAX_HEADER_BYTES = 10_000


_P = ParamSpec("_P")
_R = TypeVar("_R")


def _guard(what: str) -> Callable[[Callable[_P, _R]], Callable[_P, _R]]:
    """Turn every exception but :class:`ArchiveError` and ``FileNotFoundError`` into an
    :class:`ArchiveError` prefixed by ``what``."""

    def wrap(fn: Callable[_P, _R]) -> Callable[_P, _R]:
        def inner(*args: _P.args, **kwargs: _P.kwargs) -> _R:
            try:
                return fn(*args, **kwargs)
            except (ArchiveError, FileNotFoundError):
                raise
            except Exception as exc:  # zlib.error, BadZipFile, EOFError, MemoryError, ...
                raise ArchiveError(f"{what}: {type(exc).__name__}: {exc}") from exc

        inner.__doc__ = fn.__doc__
        return inner

    return wrap


class NpzArchive:
    """Read-only access to the ``.npy`` members of an ``.npz`` archive, header first.

    ``names`` lists the members without their ``.npy`` suffix. :meth:`header` parses a
    member's ``.npy`` header without reading its data; :meth:`read` checks the header
    (optionally against an expected ``shape``, dtype ``kinds`` and ``max_size``) and the
    byte count the zip directory records, then reads the data and the zip CRC. Use as a
    context manager. Raises :class:`ArchiveError` for any damage, ``FileNotFoundError``
    if there is no file.
    """

    @_guard("not a readable zip archive")
    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"no file at {self.path}")
        self._file_size = self.path.stat().st_size
        self._zip = zipfile.ZipFile(self.path)
        try:
            self._members = self._index(self._zip.infolist())
        except BaseException:
            self._zip.close()
            raise

    @staticmethod
    def _index(infos: Iterable[zipfile.ZipInfo]) -> dict[str, zipfile.ZipInfo]:
        members: dict[str, zipfile.ZipInfo] = {}
        for info in infos:
            if not info.filename.endswith(".npy"):
                raise ArchiveError(f"member {info.filename!r} is not an .npy array")
            name = info.filename[: -len(".npy")]
            if name in members:
                raise ArchiveError(f"member {info.filename!r} appears twice")
            members[name] = info
        return members

    def __enter__(self) -> NpzArchive:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._zip.close()

    @property
    def names(self) -> list[str]:
        return list(self._members)

    def _info(self, name: str) -> zipfile.ZipInfo:
        if name not in self._members:
            raise ArchiveError(f"missing member {name!r}; found {sorted(self._members)}")
        return self._members[name]

    @staticmethod
    def _parse_header(fp: IO[bytes]) -> NpyHeader:
        version = np.lib.format.read_magic(fp)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fp, _MAX_HEADER_BYTES)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fp, _MAX_HEADER_BYTES)
        else:
            raise ArchiveError(f"unsupported .npy format version {version}")
        return NpyHeader(tuple(int(n) for n in shape), np.dtype(dtype), bool(fortran))

    @_guard("damaged member")
    def header(self, name: str) -> NpyHeader:
        """The ``.npy`` header of member ``name`` (its data are not read)."""
        with self._zip.open(self._info(name)) as fp:
            return self._parse_header(fp)

    @_guard("damaged member")
    def read(
        self,
        name: str,
        *,
        shape: tuple[int, ...] | None = None,
        ndim: int | None = None,
        kinds: str | None = None,
        max_size: int | None = None,
    ) -> np.ndarray:
        """Member ``name`` as a new array, after checking its header.

        ``shape`` (exact), ``ndim``, ``kinds`` (allowed ``dtype.kind`` letters, e.g.
        ``"f"`` or ``"U"``) and ``max_size`` (element count) are checked before any data
        are read; the header's byte count must equal what the zip directory records.
        """
        info = self._info(name)
        with self._zip.open(info) as fp:
            head = self._parse_header(fp)
            self._check(name, head, shape, ndim, kinds, max_size)
            nbytes = head.size * head.dtype.itemsize
            self._check_sizes(name, info, fp.tell(), nbytes)
            data = fp.read(nbytes)
            if len(data) != nbytes or fp.read(1):  # the final read also checks the CRC
                raise ArchiveError(f"member {name!r} does not hold {nbytes} bytes of data")
        if nbytes == 0:
            return np.zeros(head.shape, dtype=head.dtype)
        flat = np.frombuffer(data, dtype=head.dtype)
        return flat.reshape(head.shape, order="F" if head.fortran_order else "C").copy()

    @staticmethod
    def _check(
        name: str,
        head: NpyHeader,
        shape: tuple[int, ...] | None,
        ndim: int | None,
        kinds: str | None,
        max_size: int | None,
    ) -> None:
        if head.dtype.hasobject:
            raise ArchiveError(f"{name} has an object dtype (pickled data are not read)")
        if kinds is not None and head.dtype.kind not in kinds:
            raise ArchiveError(f"{name} has dtype {head.dtype}; expected kind {kinds!r}")
        if shape is not None and head.shape != shape:
            raise ArchiveError(f"{name} must have shape {shape}; got {head.shape}")
        if ndim is not None and len(head.shape) != ndim:
            raise ArchiveError(f"{name} must be {ndim}-D; got shape {head.shape}")
        if max_size is not None and head.size > max_size:
            raise ArchiveError(f"{name} has {head.size} elements; at most {max_size} expected")

    def _check_sizes(self, name: str, info: zipfile.ZipInfo, offset: int, nbytes: int) -> None:
        if info.file_size != offset + nbytes:
            raise ArchiveError(
                f"member {name!r}: its header implies {offset + nbytes} bytes but the zip "
                f"directory records {info.file_size}"
            )
        if info.compress_size > self._file_size or info.file_size > (
            _MAX_DEFLATE_RATIO * info.compress_size + 1024
        ):
            raise ArchiveError(
                f"member {name!r}: recorded sizes ({info.compress_size} compressed, "
                f"{info.file_size} uncompressed) do not fit a {self._file_size}-byte file"
            )

    def read_text(self, name: str, max_chars: int = 1_000_000) -> str:
        """A 0-d string member (as ``np.array("...")`` saves it)."""
        head = self.header(name)
        if head.shape != () or head.dtype.kind != "U":
            raise ArchiveError(f"{name} is not a string (dtype {head.dtype}, shape {head.shape})")
        if head.dtype.itemsize > 4 * max_chars:
            raise ArchiveError(f"{name} holds more than {max_chars} characters")
        return str(self.read(name, shape=(), kinds="U").item())


def npz_checksum(data: Mapping[str, np.ndarray], names: Iterable[str]) -> str:
    """SHA-256 over the members ``names`` of ``data`` in that order: each one's name, shape
    and content (the text of a 0-d string, else its bytes). Stored beside the members, it
    lets a loader tell a damaged file from a good one."""
    digest = hashlib.sha256()
    for name in names:
        arr = data[name]
        digest.update(name.encode())
        digest.update(str(arr.shape).encode())
        text = arr.dtype.kind == "U" and arr.ndim == 0
        digest.update(str(arr.item()).encode() if text else arr.tobytes())
    return digest.hexdigest()
