"""Guarded ``.npz`` reading and the checksums of the package's ``.npz`` files.

:class:`NpzArchive` opens an ``.npz`` archive written by ``np.savez`` /
``np.savez_compressed`` (``allow_pickle=False``) and reads a member only after its
``.npy`` header has been checked -- the shape and dtype against what the caller expects,
and the implied byte count against the size the zip directory records -- so a damaged
header cannot make it allocate an absurd array. Every kind of damage (bad zip structure,
corrupt compressed data, a CRC mismatch, a truncated file, a non-``.npy`` member, an
object dtype) raises :class:`ArchiveError`, which the file loaders turn into one
``ValueError`` naming the file. The file is opened only if it is a regular file (checked
on the open descriptor, opened non-blocking, so that a FIFO cannot block); a path that
cannot be opened (not a regular file, permission denied, a name too long, ...) raises
:class:`ArchiveAccessError` with the OS reason.

Checksums: :func:`npz_member_checksum` is a SHA-256 over each member's ``.npy`` header
(dtype descriptor, Fortran order, shape) and its bytes; the HJB and leg files store it
(:func:`npz_checksum`, which left the dtype out, is kept to verify older files).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import zipfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import IO, Any, NamedTuple, ParamSpec, TypeVar

import numpy as np

from auv_gym.files import open_regular


class ArchiveError(Exception):
    """A damaged or unexpected ``.npz`` archive; the message says what, not which file."""


class ArchiveAccessError(ArchiveError):
    """The path exists but cannot be opened as a regular file; the message gives the OS
    reason (not the file name)."""


class NpyHeader(NamedTuple):
    """The ``.npy`` header of one archive member: ``shape``, ``dtype``, Fortran order."""

    shape: tuple[int, ...]
    dtype: np.dtype[Any]
    fortran_order: bool

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def fields(self) -> tuple[str, bool, tuple[int, ...]]:
        """``(descr, fortran_order, shape)`` as the ``.npy`` header spells them."""
        return str(np.lib.format.dtype_to_descr(self.dtype)), self.fortran_order, self.shape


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
        #: The header of every member read so far (for :func:`npz_member_checksum`).
        self.headers: dict[str, NpyHeader] = {}
        fh = _open_regular(self.path)
        try:
            self._file_size = os.fstat(fh.fileno()).st_size
            self._zip = zipfile.ZipFile(fh)
            self._members = self._index(self._zip.infolist())
        except BaseException:
            fh.close()
            raise
        self._fh = fh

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
        self._fh.close()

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
            self.headers[name] = head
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
        """A 0-d string member, as ``np.save`` writes ``np.array("...")`` (C order)."""
        head = self.header(name)
        if head.shape != () or head.dtype.kind != "U" or head.fortran_order:
            raise ArchiveError(
                f"{name} is not a string as np.save writes one (dtype {head.dtype}, shape "
                f"{head.shape}, fortran_order {head.fortran_order})"
            )
        if head.dtype.itemsize > 4 * max_chars:
            raise ArchiveError(f"{name} holds more than {max_chars} characters")
        return str(self.read(name, shape=(), kinds="U").item())


def as_path(path: Any) -> Path:
    """``path`` as a :class:`~pathlib.Path`; ``TypeError`` naming the argument unless it is
    a ``str`` or an ``os.PathLike`` of ``str``."""
    if isinstance(path, str) or (isinstance(path, os.PathLike) and not isinstance(path, bytes)):
        try:
            return Path(path)
        except TypeError:
            pass
    raise TypeError(f"path must be a str or os.PathLike; got {type(path).__name__}")


def _open_regular(path: Path) -> IO[bytes]:
    """``path`` opened for reading if it is a regular file (:func:`auv_gym.files.open_regular`:
    non-blocking, checked on the descriptor).

    ``FileNotFoundError`` if it does not exist (or a parent is not a folder);
    :class:`ArchiveAccessError` with the OS reason for anything else that stops it being
    read (a folder, a FIFO or device, permission denied, a name too long, a NUL byte, ...).
    """
    try:
        return open_regular(path)
    except (FileNotFoundError, NotADirectoryError):
        raise FileNotFoundError(f"no file at {path}") from None
    except OSError as exc:
        raise ArchiveAccessError(f"cannot open it: {exc.strerror or exc}") from None
    except ValueError as exc:  # SpecialFileError (FIFO, device, socket), a NUL byte
        raise ArchiveAccessError(f"cannot open it: {exc}") from None


def npz_member_checksum(
    data: Mapping[str, np.ndarray],
    names: Iterable[str],
    headers: Mapping[str, NpyHeader] | None = None,
) -> str:
    """SHA-256 over the members ``names`` of ``data`` in that order: each one's name, its
    ``.npy`` header fields (dtype descriptor with its byte order, Fortran order, shape) and
    its bytes (C order).

    A writer passes the arrays it will save (the header fields are those ``np.save``
    writes for them); a reader passes what it read and ``headers``, the headers in the
    file (:attr:`NpzArchive.headers`), so that a file whose header was edited -- a byte
    order flipped, the Fortran flag set, the shape changed -- no longer matches.
    """
    digest = hashlib.sha256()
    for name in names:
        arr = np.asarray(data[name])
        if headers is not None:
            descr, fortran, shape = headers[name].fields()
        else:
            head = np.lib.format.header_data_from_array_1_0(arr)
            descr, fortran, shape = str(head["descr"]), head["fortran_order"], head["shape"]
        raw = arr.tobytes()
        fields = [name, descr, bool(fortran), [int(n) for n in shape], len(raw)]
        digest.update(json.dumps(fields).encode() + b"\n")
        digest.update(raw)
    return digest.hexdigest()


def npz_checksum(data: Mapping[str, np.ndarray], names: Iterable[str]) -> str:
    """The checksum of older files (HJB format 1, leg formats 1-2; new files use
    :func:`npz_member_checksum`): SHA-256 over the members ``names`` of ``data`` in that
    order, each one's name, shape and content (the text of a 0-d string, else its bytes);
    it leaves out the dtype."""
    digest = hashlib.sha256()
    for name in names:
        arr = data[name]
        digest.update(name.encode())
        digest.update(str(arr.shape).encode())
        text = arr.dtype.kind == "U" and arr.ndim == 0
        digest.update(str(arr.item()).encode() if text else arr.tobytes())
    return digest.hexdigest()
