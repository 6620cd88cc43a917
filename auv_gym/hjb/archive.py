"""The file frame both solution records share (:class:`~auv_gym.hjb.HJBSolution`,
:class:`~auv_gym.hjb.LegSolution`): a ``.npz`` of the config and metadata as JSON, float
tables and a checksum over all of them, written atomically and read through the guarded
:class:`~auv_gym.npz_archive.NpzArchive`, every failure one error naming the file."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np

from auv_gym.io import write_atomic
from auv_gym.npz_archive import ArchiveAccessError, NpyHeader, NpzArchive, npz_member_checksum

_T = TypeVar("_T")

#: ``(exception types, reason)`` pairs: an error of those types while reading a file means
#: the file is unusable, reported as ``"<path> <reason>: <error>"``.
Damage = tuple[tuple[tuple[type[Exception], ...], str], ...]


class SolutionArchive:
    """Save/load frame of a record with a ``config`` (``to_json()``) and float tables.

    A class using it names its tables (:attr:`ARRAYS`, stored as float64 in this order
    after ``config_json`` and ``meta_json``), what its file is called in messages
    (:attr:`FILE_KIND`) and its metadata (:meth:`_meta`); reading the members back is its
    own (:meth:`_read` runs it inside the shared error handling).
    """

    ARRAYS: ClassVar[tuple[str, ...]]
    FILE_KIND: ClassVar[str]

    def _meta(self) -> dict[str, Any]:
        """The JSON metadata stored in ``meta_json`` (format version included)."""
        raise NotImplementedError

    @classmethod
    def _members(cls) -> tuple[str, ...]:
        """The members the checksum covers, in order."""
        return ("config_json", "meta_json", *cls.ARRAYS)

    def _payload(self) -> dict[str, np.ndarray]:
        """Every member but the checksum."""
        config: Any = getattr(self, "config")  # noqa: B009 -- the record's own field
        data: dict[str, np.ndarray] = {
            "config_json": np.array(config.to_json()),
            "meta_json": np.array(json.dumps(self._meta(), sort_keys=True)),
        }
        for name in self.ARRAYS:
            data[name] = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
        return data

    @classmethod
    def _checksum(
        cls, data: dict[str, np.ndarray], headers: dict[str, NpyHeader] | None = None
    ) -> str:
        """:func:`~auv_gym.npz_archive.npz_member_checksum` over :meth:`_members`."""
        return npz_member_checksum(data, cls._members(), headers)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the record to ``path`` (``.npz``) atomically; returns the path."""
        path = Path(path)
        data = self._payload()
        data["checksum"] = np.array(self._checksum(data))
        write_atomic(path, lambda fh: np.savez_compressed(fh, **data))  # type: ignore[arg-type]
        return path

    @classmethod
    def _read(cls, path: Path, build: Callable[[NpzArchive], _T], damage: Damage) -> _T:
        """``build`` on the archive at ``path``: ``FileNotFoundError`` if there is none,
        ``ValueError`` naming the file if it cannot be opened (with the OS reason) or if
        ``build`` (or the archive) raises one of the ``damage`` types."""
        try:
            with NpzArchive(path) as archive:
                return build(archive)
        except FileNotFoundError:
            raise FileNotFoundError(f"no {cls.FILE_KIND} file at {path}") from None
        except ArchiveAccessError as exc:
            raise ValueError(f"cannot read the {cls.FILE_KIND} file {path}: {exc}") from None
        except Exception as exc:
            for kinds, reason in damage:
                if isinstance(exc, kinds):
                    raise ValueError(f"{path} {reason}: {exc}") from None
            raise
