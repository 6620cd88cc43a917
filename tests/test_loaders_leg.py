"""World-frame leg files (``LegSolution.load``) under damage: every damage the input
catalogue found (corrupt deflate data, a garbled central directory, a non-.npy member, a
huge shape header, bad metadata, NaN tables behind a recomputed checksum) and any
byte-level damage chosen by hypothesis give one ``ValueError`` naming the file, or load
exactly what was saved."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_loaders_properties import _damaged

from auv_gym.hjb import HJBConfig
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.hjb.world.solver import solve_leg


@pytest.fixture(scope="module")
def leg(tmp_path_factory: pytest.TempPathFactory) -> tuple[LegSolution, bytes]:
    sol = solve_leg(HJBConfig(), (0.0, 0.0), (0.2, 0.0), h=0.05, n_theta=8, margin=0.25)
    path = sol.save(tmp_path_factory.mktemp("leg") / "leg.npz")
    return sol, path.read_bytes()


def _members(raw: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(raw)) as z:
        return {n: z.read(n) for n in z.namelist()}


def _zip(members: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", method) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return buf.getvalue()


def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr)
    return buf.getvalue()


def _resaved(sol: LegSolution, **arrays: np.ndarray) -> bytes:
    """The file of ``sol`` with some arrays replaced and a *valid* checksum recomputed."""
    data = sol._payload()
    data.update(arrays)
    data["checksum"] = np.array(LegSolution._checksum(data))
    return _zip({f"{k}.npy": _npy(v) for k, v in data.items()})


def _corrupt_deflate(raw: bytes) -> bytes:
    out = bytearray(raw)
    with zipfile.ZipFile(io.BytesIO(raw)) as z:
        info = z.getinfo("value.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    for k in range(start + 8, start + 40):
        out[k] ^= 0x5A
    return bytes(out)


def _huge_header(raw: bytes) -> bytes:
    members = _members(raw)
    head = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        head, {"descr": "<f8", "fortran_order": False, "shape": (2**40,)}
    )
    members["history.npy"] = np.lib.format.magic(1, 0) + head.getvalue()[8:] + b"\0" * 64
    return _zip(members)


def _nonnpy(raw: bytes) -> bytes:
    members = _members(raw)
    members["value.npy"] = b"this is not an npy member at all" * 4
    return _zip(members)


def _garbled_directory(raw: bytes) -> bytes:
    out = bytearray(raw)
    end = out.rfind(b"PK\x05\x06")
    cd = int.from_bytes(out[end + 16 : end + 20], "little")
    out[cd + 10 : cd + 12] = (99).to_bytes(2, "little")  # compression method 99
    return bytes(out)


DAMAGES = {
    "corrupt deflate data": _corrupt_deflate,
    "huge shape header": _huge_header,
    "non-npy member": _nonnpy,
    "garbled central directory": _garbled_directory,
    "truncated": lambda raw: raw[: len(raw) // 2],
}


@pytest.mark.parametrize("kind", sorted(DAMAGES))
def test_a_damaged_leg_file_is_one_value_error_naming_it(
    tmp_path: Path, leg: tuple[LegSolution, bytes], kind: str
) -> None:
    path = tmp_path / "leg.npz"
    path.write_bytes(DAMAGES[kind](leg[1]))
    with pytest.raises(ValueError, match="leg.npz") as info:
        LegSolution.load(path)
    assert type(info.value) is ValueError


@pytest.mark.parametrize("table", ["value", "control"])
def test_nan_tables_are_refused_even_with_a_valid_checksum(
    tmp_path: Path, leg: tuple[LegSolution, bytes], table: str
) -> None:
    sol = leg[0]
    bad = np.array(getattr(sol, table))
    bad[0, 1, 1] = np.nan
    path = tmp_path / "leg.npz"
    path.write_bytes(_resaved(sol, **{table: bad}))
    with pytest.raises(ValueError, match=rf"leg\.npz.*{table} holds non-finite"):
        LegSolution.load(path)


def test_infinite_metadata_is_refused(tmp_path: Path, leg: tuple[LegSolution, bytes]) -> None:
    sol = leg[0]
    meta = json.loads(str(sol._payload()["meta_json"].item()))
    meta["n_theta"] = float("inf")
    path = tmp_path / "leg.npz"
    path.write_bytes(_resaved(sol, meta_json=np.array(json.dumps(meta))))
    with pytest.raises(ValueError, match="leg.npz"):
        LegSolution.load(path)


def test_an_undamaged_file_loads_exactly(tmp_path: Path, leg: tuple[LegSolution, bytes]) -> None:
    sol, raw = leg
    path = tmp_path / "leg.npz"
    path.write_bytes(raw)
    back = LegSolution.load(path)
    for name in ("xs", "ys", "thetas", "value", "control", "history"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sol, name))


@settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_any_byte_damage_of_a_leg_file_is_refused_or_harmless(
    tmp_path: Path, leg: tuple[LegSolution, bytes], data: st.DataObject
) -> None:
    sol, raw = leg
    path = tmp_path / "damaged.npz"
    path.write_bytes(data.draw(_damaged(raw)))
    try:
        back = LegSolution.load(path)
    except ValueError as exc:
        assert type(exc) is ValueError and str(path) in str(exc)
        return
    assert back.config == sol.config and back.current_key == sol.current_key
    for name in ("start", "target", "xs", "ys", "thetas", "value", "control", "history"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sol, name))
