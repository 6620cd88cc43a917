"""File loaders under any byte-level damage (hypothesis: flips, insertions, deletions,
truncation at chosen offsets): a damaged HJB solution or field ``.npz`` gives one
``ValueError`` naming the file, or -- if the damage missed everything the loader reads --
loads exactly what was saved. Named kinds of damage are in ``test_loaders_damage``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_loaders_damage import _field

from auv_gym.fields import UncertaintyField
from auv_gym.hjb import HJBConfig, HJBSolution, solve_hjb

TINY = HJBConfig(n_r=4, n_phi=4, n_controls=3)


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
