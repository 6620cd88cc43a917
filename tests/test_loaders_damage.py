"""Damaged ``.npz`` files, made byte by byte (zip headers, compressed data, ``.npy``
headers), and the field loader's answer to each: one ``ValueError`` naming the file. The
helpers also serve ``test_hjb_files`` and ``test_loaders_properties``."""

from __future__ import annotations

import io
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from auv_gym.fields import UncertaintyField


# -- byte-level damage of the archive ---------------------------------------------------------
def _members(path: Path) -> dict[str, bytes]:
    """The raw ``.npy`` bytes of each member of an archive."""
    with zipfile.ZipFile(path) as zf:
        return {info.filename: zf.read(info) for info in zf.infolist()}


def _rezip(path: Path, members: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, raw in members.items():
            zf.writestr(name, raw)
    return path


def _npy(header_shape: tuple[int, ...], dtype: str, data: bytes) -> bytes:
    """An ``.npy`` file whose header claims ``header_shape`` but holds ``data``."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": dtype, "fortran_order": False, "shape": header_shape}
    )
    return buf.getvalue() + data


def _central_entry(raw: bytes, name: str) -> int:
    """Offset of ``name``'s entry in the zip central directory of ``raw``."""
    pos = raw.index(b"PK\x01\x02")
    while raw[pos : pos + 4] == b"PK\x01\x02":
        n, m, k = struct.unpack("<HHH", raw[pos + 28 : pos + 34])
        if raw[pos + 46 : pos + 46 + n].decode() == name:
            return pos
        pos += 46 + n + m + k
    raise AssertionError(f"{name} not in the central directory")


def _patch(raw: bytes, offset: int, fmt: str, *values: int) -> bytes:
    return raw[:offset] + struct.pack(fmt, *values) + raw[offset + struct.calcsize(fmt) :]


def _npy_data(raw: bytes) -> bytes:
    """The data part of an ``.npy`` file (after its header)."""
    buf = io.BytesIO(raw)
    assert np.lib.format.read_magic(buf) == (1, 0)
    np.lib.format.read_array_header_1_0(buf)
    return raw[buf.tell() :]


def _corrupt_deflate(path: Path, out: Path, member: str = "value.npy") -> Path:
    raw = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo(member)
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    for k in range(8):  # scramble a run in the middle of the compressed stream
        raw[start + info.compress_size // 2 + k] ^= 0xA5
    out.write_bytes(bytes(raw))
    return out


def _set_in_both_headers(
    path: Path, out: Path, field: int, fmt: str, value: int, member: str = "value.npy"
) -> Path:
    """Set a field of ``member``'s local header (offset ``field``) and the matching
    central-directory field (local offset + 2) to ``value``."""
    raw = path.read_bytes()
    with zipfile.ZipFile(path) as zf:
        local = zf.getinfo(member).header_offset
    raw = _patch(raw, local + field, fmt, value)
    raw = _patch(raw, _central_entry(raw, member) + field + 2, fmt, value)
    out.write_bytes(raw)
    return out


def _extra_member(path: Path, out: Path) -> Path:
    return _rezip(out, {**_members(path), "notes.txt": b"not an array"})


def _huge_header(path: Path, out: Path, member: str = "value.npy") -> Path:
    members = _members(path)
    members[member] = _npy((10**12, 16), "<f8", _npy_data(members[member]))
    return _rezip(out, members)


def _huge_header_matching_directory(path: Path, out: Path, member: str = "value.npy") -> Path:
    """A header claiming 3.2 GB and a zip directory that agrees (``file_size`` patched):
    only the compression-ratio bound shows that a small file cannot hold it."""
    members = _members(path)
    n = 400_000_000
    members[member] = _npy((n,), "<f8", _npy_data(members[member]))
    raw = _rezip(out, members).read_bytes()
    header_len = len(_npy((n,), "<f8", b""))
    raw = _patch(raw, _central_entry(raw, member) + 24, "<I", header_len + 8 * n)
    out.write_bytes(raw)
    return out


def _truncate(keep: Callable[[int], int]) -> Callable[[Path, Path], Path]:
    def cut(path: Path, out: Path) -> Path:
        raw = path.read_bytes()
        out.write_bytes(raw[: keep(len(raw))])
        return out

    return cut


_BYTE_DAMAGE: dict[str, Callable[[Path, Path], Path]] = {
    "corrupt compressed data": _corrupt_deflate,
    "unknown compression method": lambda p, o: _set_in_both_headers(p, o, 8, "<H", 99),
    "encrypted flag set": lambda p, o: _set_in_both_headers(p, o, 6, "<H", 0x0001),
    "a non-.npy member": _extra_member,
    "a huge shape header": _huge_header,
    "a huge shape header the zip directory agrees with": _huge_header_matching_directory,
    "truncated to half": _truncate(lambda n: n // 2),
    "truncated by one byte": _truncate(lambda n: n - 1),
    "end record cut off": _truncate(lambda n: n - 22),
    "only the first 100 bytes": _truncate(lambda n: 100),
    "empty file": _truncate(lambda n: 0),
}


def _field() -> UncertaintyField:
    rng = np.random.default_rng(3)
    land = np.zeros((3, 4), dtype=bool)
    land[0, :2] = True
    return UncertaintyField(
        np.array([0.0, 0.5, 1.5, 2.0]),
        np.array([10.0, 10.25, 11.0]),
        np.where(land, 0.0, rng.random((3, 4))),
        land,
        name="tiny",
        fill_value=0.125,
        metadata={"source": "test", "n": [1, 2]},
    )


# -- named kinds of damage of a field file ----------------------------------------------------
def _header_only(member: str, shape: tuple[int, ...], dtype: str) -> Callable[[Path, Path], Path]:
    """Replace ``member`` by an ``.npy`` header claiming ``shape``/``dtype`` and no data."""

    def edit(path: Path, out: Path) -> Path:
        return _rezip(out, {**_members(path), f"{member}.npy": _npy(shape, dtype, b"")})

    return edit


def _replace(member: str, array: np.ndarray) -> Callable[[Path, Path], Path]:
    def edit(path: Path, out: Path) -> Path:
        buf = io.BytesIO()
        np.save(buf, array)
        return _rezip(out, {**_members(path), f"{member}.npy": buf.getvalue()})

    return edit


def _cut(keep: Callable[[int], int]) -> Callable[[Path, Path], Path]:
    def edit(path: Path, out: Path) -> Path:
        raw = path.read_bytes()
        out.write_bytes(raw[: keep(len(raw))])
        return out

    return edit


_FIELD_DAMAGE: dict[str, Callable[[Path, Path], Path]] = {
    "corrupt compressed values": lambda p, o: _corrupt_deflate(p, o, "values.npy"),
    "unknown compression method": lambda p, o: _set_in_both_headers(p, o, 8, "<H", 99, "lon.npy"),
    "encrypted flag set": lambda p, o: _set_in_both_headers(p, o, 6, "<H", 1, "lat.npy"),
    "a non-.npy member": lambda p, o: _rezip(o, {**_members(p), "readme.txt": b"hello"}),
    "a huge values header": lambda p, o: _huge_header(p, o, "values.npy"),
    "a huge lon header": lambda p, o: _huge_header(p, o, "lon.npy"),
    "a huge header the zip directory agrees with": lambda p, o: _huge_header_matching_directory(
        p, o, "values.npy"
    ),
    "values of the wrong shape in the header": _header_only("values", (4, 3), "<f8"),
    "values are strings": _replace("values", np.full((3, 4), "x")),
    "lon is 2-D": _replace("lon", np.zeros((2, 2))),
    "values are objects": _header_only("values", (3, 4), "|O"),
    "meta is a huge string": _header_only("meta", (), "<U100000000"),
    "meta is a JSON null": _replace("meta", np.array("null")),
    "meta fill_value is a list": _replace("meta", np.array('{"fill_value": [1]}')),
    "meta fill_value overflows": _replace("meta", np.array('{"fill_value": 1' + "0" * 400 + "}")),
    "meta nested too deep": _replace("meta", np.array("[" * 100_000 + "]" * 100_000)),
    "truncated to half": _cut(lambda n: n // 2),
    "last byte missing": _cut(lambda n: n - 1),
}


@pytest.mark.parametrize("kind", list(_FIELD_DAMAGE))
def test_a_damaged_field_file_is_one_value_error_naming_the_file(tmp_path: Path, kind: str) -> None:
    good = tmp_path / "field.npz"
    _field().to_npz(good)
    bad = _FIELD_DAMAGE[kind](good, tmp_path / "bad.npz")
    with pytest.raises(ValueError) as info:
        UncertaintyField.from_npz(bad)
    assert type(info.value) is ValueError and str(bad) in str(info.value)
