"""Catalogue, file loaders: damaged HJB solutions (``HJBSolution.load`` and the cache
over them), fields (``UncertaintyField.from_npz`` / ``from_netcdf``), missions
(``Mission.from_json``) and world-frame legs (``auv_gym.hjb.LegSolution.load``).

Each damaged file is made from a valid one (written by the library) in a temporary
folder; the refusal must be a ``ValueError`` naming the file (a missing file: the
documented ``FileNotFoundError``)."""

from __future__ import annotations

import io
import json
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

NOT_FOUND = (ValueError, FileNotFoundError, IsADirectoryError)
Damage = Callable[[bytes], bytes]


def _members(raw: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        return {i.filename: zf.read(i) for i in zf.infolist()}


def _zip(members: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=True)
    return buf.getvalue()


def _npy_header(shape: tuple[int, ...], descr: str, data: bytes) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": descr, "fortran_order": False, "shape": shape}
    )
    return buf.getvalue() + data


def _replace(member: str, fn: Callable[[bytes], bytes]) -> Damage:
    def damage(raw: bytes) -> bytes:
        m = _members(raw)
        m[member] = fn(m[member])
        return _zip(m)

    return damage


def _member_offset(raw: bytes, member: str) -> tuple[int, int]:
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        info = zf.getinfo(member)
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    return start, info.compress_size


def _deflate_flip(member: str) -> Damage:
    def damage(raw: bytes) -> bytes:
        start, size = _member_offset(raw, member)
        b = bytearray(raw)
        for k in range(8):
            b[start + size // 2 + k] ^= 0xA5
        return bytes(b)

    return damage


def _bad_crc(member: str) -> Damage:
    def damage(raw: bytes) -> bytes:
        with zipfile.ZipFile(io.BytesIO(raw)) as zf:
            info = zf.getinfo(member)
        b = bytearray(raw)
        b[info.header_offset + 14 : info.header_offset + 18] = struct.pack("<I", info.CRC ^ 1)
        pos = raw.index(b"PK\x01\x02")
        while raw[pos : pos + 4] == b"PK\x01\x02":
            n, m, k = struct.unpack("<HHH", raw[pos + 28 : pos + 34])
            if raw[pos + 46 : pos + 46 + n].decode() == member:
                b[pos + 16 : pos + 20] = struct.pack("<I", info.CRC ^ 1)
            pos += 46 + n + m + k
        return bytes(b)

    return damage


def _drop(member: str) -> Damage:
    return lambda raw: _zip({k: v for k, v in _members(raw).items() if k != member})


def generic_damages(member: str) -> list[tuple[str, Damage]]:
    """Byte-level damage of an ``.npz`` archive whose array member is ``member``."""
    rng = np.random.default_rng(8)
    return [
        ("empty file", lambda raw: b""), ("truncated to half", lambda raw: raw[: len(raw) // 2]),
        ("first 10 bytes", lambda raw: raw[:10]), ("random bytes", lambda raw: rng.bytes(len(raw))),
        ("a text file", lambda raw: b"not an archive\n"), ("zip of no members", lambda raw: _zip({})),
        ("corrupt compressed data", _deflate_flip(member)), ("bad CRC", _bad_crc(member)),
        ("central directory garbled", lambda raw: raw[: raw.rindex(b"PK\x01\x02") + 10] + b"\xff" * 20 + raw[raw.rindex(b"PK\x01\x02") + 30 :]),
        ("non-.npy member added", lambda raw: _zip({**_members(raw), "notes.txt": b"hello"})),
        ("member is not .npy", _replace(member, lambda b: b"this is not an npy file")),
        ("member .npy header cut", _replace(member, lambda b: b[:20])),
        ("member data cut", _replace(member, lambda b: b[: len(b) - 8])),
        ("huge shape header", _replace(member, lambda b: _npy_header((2**40,), "<f8", b"\0" * 64))),
        ("negative shape header", _replace(member, lambda b: _npy_header((-5,), "<f8", b"\0" * 64))),
        ("wrong dtype header", _replace(member, lambda b: _npy_header((4,), "<i8", b"\0" * 32))),
        ("pickled object member", _replace(member, lambda b: _npy(np.array([{"x": 1}], dtype=object)))),
        ("member missing", _drop(member)),
    ]  # fmt: skip


class Fixtures:
    """Valid files, written once per run by the library itself."""

    def __init__(self, root: Path) -> None:
        self.root = root
        root.mkdir(parents=True, exist_ok=True)
        self._made: dict[str, Path] = {}
        self._count = 0

    def valid(self, kind: str) -> Path:
        if kind not in self._made:
            self._made[kind] = getattr(self, f"_make_{kind}")(self.root / f"valid_{kind}")
        return self._made[kind]

    def path(self, label: str, suffix: str) -> Path:
        """A fresh, unique file name for one damaged copy (known before it is written)."""
        self._count += 1
        slug = "".join(c if c.isalnum() else "_" for c in label)[:40]
        return self.root / f"bad{self._count:03d}_{slug}{suffix}"

    def damaged(self, kind: str, damage: Damage, dst: Path) -> Path:
        dst.write_bytes(damage(self.valid(kind).read_bytes()))
        return dst

    @staticmethod
    def _make_hjb(p: Path) -> Path:
        from auv_gym.hjb import HJBConfig, solve_hjb

        return solve_hjb(HJBConfig(n_r=8, n_phi=8, n_controls=5)).save(p.with_suffix(".npz"))

    @staticmethod
    def _make_field(p: Path) -> Path:
        from auv_gym.fields import UncertaintyField

        lon, lat = np.linspace(-125, -122, 7), np.linspace(35, 38, 5)
        vals = np.add.outer(lat, lon) ** 2
        land = np.zeros((5, 7), bool)
        land[:, -1] = True
        UncertaintyField(lon, lat, vals, land).to_npz(p.with_suffix(".npz"))
        return p.with_suffix(".npz")

    @staticmethod
    def _make_leg(p: Path) -> Path:
        from auv_gym.hjb import HJBConfig, LegSolution

        xs = ys = np.linspace(-1.0, 1.0, 5)
        leg = LegSolution(
            config=HJBConfig(), start=np.zeros(2), target=np.array([0.5, 0.0]), current_key="none",
            margin=0.5, h=0.5, n_theta=4, xs=xs, ys=ys, thetas=-np.pi + np.arange(4) * np.pi / 2,
            value=np.ones((4, 5, 5)), control=np.zeros((4, 5, 5)),
        )  # fmt: skip
        return leg.save(p.with_suffix(".npz"))

    @staticmethod
    def _make_mission(p: Path) -> Path:
        from auv_gym.planning import Mission

        m = Mission(waypoints=np.array([[0.0, 0.0], [0.5, 0.2], [1.0, 0.8]]), total_reduction=1.5)
        m.to_json(p.with_suffix(".json"))
        return p.with_suffix(".json")


def _reseal(cls_name: str, edit: Callable[[dict[str, np.ndarray]], None]) -> Damage:
    """Edit the arrays of a solution/leg archive and recompute its checksum (a file the
    writer could have produced from bad tables)."""

    def damage(raw: bytes) -> bytes:
        import auv_gym.hjb

        klass = getattr(auv_gym.hjb, cls_name)
        with np.load(io.BytesIO(raw), allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
        edit(data)
        data["checksum"] = np.array(
            klass._checksum({k: v for k, v in data.items() if k != "checksum"})
        )
        buf = io.BytesIO()
        np.savez_compressed(buf, **data)  # type: ignore[arg-type]
        return buf.getvalue()

    return damage


def _set(key: str, value: Any) -> Callable[[dict[str, np.ndarray]], None]:
    def edit(d: dict[str, np.ndarray]) -> None:
        if callable(value):
            d[key] = value(d[key])
        else:
            d[key] = np.array(value)

    return edit


def _meta(key: str, value: Any) -> Callable[[dict[str, np.ndarray]], None]:
    def edit(d: dict[str, np.ndarray]) -> None:
        meta = json.loads(str(d["meta_json"].item()))
        meta[key] = value
        d["meta_json"] = np.array(json.dumps(meta))

    return edit
