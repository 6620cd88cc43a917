"""File loaders under damage: a damaged HJB solution or field ``.npz`` gives one
``ValueError`` naming the file, or -- if the damage missed everything the loader reads --
loads exactly what was saved. Named kinds of damage first, then hypothesis: any byte flips,
truncation, insertion or deletion at hypothesis-chosen offsets."""

from __future__ import annotations

import io
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_hjb_files import (
    _corrupt_deflate,
    _huge_header,
    _huge_header_matching_directory,
    _members,
    _npy,
    _rezip,
    _set_in_both_headers,
)

from auv_gym.fields import UncertaintyField
from auv_gym.hjb import HJBConfig, HJBSolution, solve_hjb

TINY = HJBConfig(n_r=4, n_phi=4, n_controls=3)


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


# -- any byte-level damage ----------------------------------------------------------------------
@st.composite
def _damaged(draw: st.DrawFn, raw: bytes) -> bytes:
    """``raw`` after 1-3 flips, insertions, deletions or a truncation; offsets anywhere, or
    in the last 600 bytes (the zip central directory and end record) half of the time."""
    out = bytearray(raw)
    for _ in range(draw(st.integers(1, 3))):
        n = len(out)
        if n == 0:
            break
        offset = draw(st.one_of(st.integers(0, n - 1), st.integers(max(0, n - 600), n - 1)))
        kind = draw(st.sampled_from(["flip", "insert", "delete", "truncate"]))
        if kind == "flip":
            out[offset] ^= draw(st.integers(1, 255))
        elif kind == "insert":
            out[offset:offset] = draw(st.binary(min_size=1, max_size=16))
        elif kind == "delete":
            del out[offset : offset + draw(st.integers(1, 16))]
        else:
            del out[offset:]
    return bytes(out)


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


@pytest.fixture(scope="module")
def solution_bytes(tmp_path_factory: pytest.TempPathFactory) -> tuple[HJBSolution, bytes]:
    sol = solve_hjb(TINY)
    path = sol.save(tmp_path_factory.mktemp("sol") / "sol.npz")
    return sol, path.read_bytes()


@pytest.fixture(scope="module")
def field_bytes(tmp_path_factory: pytest.TempPathFactory) -> tuple[UncertaintyField, bytes]:
    field = _field()
    path = tmp_path_factory.mktemp("field") / "field.npz"
    field.to_npz(path)
    return field, path.read_bytes()


_PROPERTY = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@_PROPERTY
@given(data=st.data())
def test_any_byte_damage_of_a_solution_file_is_refused_or_harmless(
    tmp_path: Path, solution_bytes: tuple[HJBSolution, bytes], data: st.DataObject
) -> None:
    sol, raw = solution_bytes
    path = tmp_path / "damaged.npz"
    path.write_bytes(data.draw(_damaged(raw)))
    try:
        back = HJBSolution.load(path)
    except ValueError as exc:
        assert type(exc) is ValueError and str(path) in str(exc)
        event(f"refused: {str(exc).split(': ', 2)[-1][:40]}")
        return
    event("loaded identically")
    assert back.config == sol.config and back.method == sol.method
    assert back.iterations == sol.iterations
    for name in ("residual", "error_bound", "wall_time"):
        assert _same(getattr(back, name), getattr(sol, name))
    for name in ("r", "phi", "value", "control", "history"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sol, name))


@_PROPERTY
@given(data=st.data())
def test_any_byte_damage_of_a_field_file_is_refused_or_harmless(
    tmp_path: Path, field_bytes: tuple[UncertaintyField, bytes], data: st.DataObject
) -> None:
    field, raw = field_bytes
    path = tmp_path / "damaged.npz"
    path.write_bytes(data.draw(_damaged(raw)))
    try:
        back = UncertaintyField.from_npz(path)
    except ValueError as exc:
        assert type(exc) is ValueError and str(path) in str(exc)
        event(f"refused: {str(exc).split(': ', 2)[-1][:40]}")
        return
    event("loaded identically")
    for name in ("lon", "lat", "values", "land"):
        np.testing.assert_array_equal(getattr(back, name), getattr(field, name))
    assert back.name == field.name and back.fill_value == field.fill_value
    assert back.metadata == field.metadata
