"""Mission files: exact round trip, and every damaged file refused with one ValueError
naming it (bad JSON, wrong types, missing or unknown keys, non-finite or out-of-range
values, content changed after writing), including any byte-level corruption."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auv_gym.config import MAX_COORDINATE
from auv_gym.planning import AnnealingHistory, Mission

SHIPPED = Path(__file__).resolve().parents[1] / "baselines" / "missions"


def _mission() -> Mission:
    wp = np.array([[-122.5, 36.5], [-123.25, 36.75], [-123.875, 37.0625], [-122.75, 38.0]])
    hist = AnnealingHistory([100.0, 99.0, 98.01], [-1.5, -2.25, -2.5], [1.0, 0.5, 0.25],
                            [19, 40, 80], [0.01, 0.01, 0.01])  # fmt: skip
    info = {"attempts": 139, "schedule": {"t0": 100.0, "cooling": 0.99}, "allow_land": True}
    return Mission(wp, 3.0625, d_r=0.3, v_r=2.0, method="paper", seed=7,
                   field_name="california-synthetic", history=hist, info=info)  # fmt: skip


def _same(a: Mission, b: Mission) -> bool:
    def eq(x: float, y: float) -> bool:
        return x == y or (math.isnan(x) and math.isnan(y))

    return (
        np.array_equal(a.waypoints, b.waypoints)
        and eq(a.total_reduction, b.total_reduction)
        and (a.d_r, a.v_r, a.method, a.seed, a.field_name) == (b.d_r, b.v_r, b.method, b.seed, b.field_name)
        and a.history == b.history
        and a.info == b.info
    )  # fmt: skip


def test_round_trip_is_exact_and_the_file_records_its_digest(tmp_path: Path) -> None:
    m = _mission()
    path = tmp_path / "m.json"
    m.to_json(path)
    data = json.loads(path.read_text())
    assert len(data["sha256"]) == 64
    assert _same(Mission.from_json(path), m)
    # A digit changed in a waypoint still parses and passes every type and range check:
    # only the digest can tell.
    text = path.read_text()
    assert "-123.25" in text
    path.write_text(text.replace("-123.25", "-123.35"))
    with pytest.raises(ValueError, match="sha256") as exc:
        Mission.from_json(path)
    assert str(path) in str(exc.value)
    # Edited on purpose: without the digest it loads, with the edit.
    data = json.loads(path.read_text())
    del data["sha256"]
    path.write_text(json.dumps(data))
    assert Mission.from_json(path).waypoints[1, 0] == -123.35


def test_the_shipped_missions_load() -> None:
    files = sorted(SHIPPED.glob("sa_*.json"))
    assert len(files) == 3
    for f in files:
        m = Mission.from_json(f)
        assert m.waypoints.shape == (15, 2) and m.method == "paper"


def _valid() -> dict[str, Any]:
    return _mission().to_dict()


def _set(**changes: Any) -> dict[str, Any]:
    return {**_valid(), **changes}


def _without(key: str) -> dict[str, Any]:
    d = _valid()
    del d[key]
    return d


BAD_TEXTS = {
    "truncated JSON": '{"waypoints": [[0.0, 0.0], [1.0',
    "null JSON": "null",
    "a list": "[[0.0, 0.0], [1.0, 1.0]]",
    "a string": '"mission"',
    "NaN waypoint": '{"waypoints": [[NaN, 0.0], [1.0, 1.0]]}',
    "Infinity waypoint": '{"waypoints": [[0.0, Infinity], [1.0, 1.0]]}',
    "overflowing literal": '{"waypoints": [[0.0, 1e400], [1.0, 1.0]]}',
    "huge integer": '{"waypoints": [[0.0, ' + "9" * 400 + "], [1.0, 1.0]]}",
}

BAD_DATA = {
    "missing waypoints": (_without("waypoints"), "waypoints"),
    "unknown key": (_set(waypoint=[[0, 0], [1, 1]]), "unknown"),
    "one waypoint": (_set(waypoints=[[0.0, 0.0]]), "waypoints"),
    "ragged waypoints": (_set(waypoints=[[0.0, 0.0], [1.0]]), "waypoints"),
    "string coordinates": (_set(waypoints=[["0.0", "0.0"], [1.0, 1.0]]), "waypoints"),
    "bool coordinates": (_set(waypoints=[[True, 0.0], [1.0, 1.0]]), "waypoints"),
    "flat waypoints": (_set(waypoints=[0.0, 0.0, 1.0, 1.0]), "waypoints"),
    "coordinate 1e15": (_set(waypoints=[[0.0, 0.0], [1e15, 1.0]]), "waypoints"),
    "coordinate just beyond": (_set(waypoints=[[0.0, 0.0], [-MAX_COORDINATE * 1.001, 0.0]]), "waypoints"),
    "string d_r": (_set(d_r="0.3"), "d_r"),
    "negative d_r": (_set(d_r=-0.3), "d_r"),
    "zero v_r": (_set(v_r=0.0), "v_r"),
    "list v_r": (_set(v_r=[2.0]), "v_r"),
    "infinite total_reduction": (_set(total_reduction=float("inf")), "total_reduction"),
    "string total_reduction": (_set(total_reduction="6.0"), "total_reduction"),
    "float seed": (_set(seed=1.5), "seed"),
    "negative seed": (_set(seed=-1), "seed"),
    "bool seed": (_set(seed=True), "seed"),
    "numeric method": (_set(method=3), "method"),
    "null field_name": (_set(field_name=None), "field_name"),
    "history not an object": (_set(history=[1, 2]), "history"),
    "history missing a list": (_set(history={"temperature": [1.0]}), "history"),
    "history strings": (_set(history={**_valid()["history"], "energy": ["a", "b", "c"]}), "energy"),
    "history float attempts": (_set(history={**_valid()["history"], "attempts": [1.5, 2, 3]}), "attempts"),
    "history lengths differ": (_set(history={**_valid()["history"], "energy": [1.0]}), "lengths"),
    "info a list": (_set(info=[1, 2]), "info"),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(BAD_TEXTS))
def test_damaged_mission_texts_raise_one_value_error_naming_the_file(
    tmp_path: Path, name: str
) -> None:
    path = tmp_path / "bad.json"
    path.write_text(BAD_TEXTS[name])
    with pytest.raises(ValueError, match="not a valid mission file") as exc:
        Mission.from_json(path)
    assert str(path) in str(exc.value)
    assert exc.value.__cause__ is None and exc.value.__suppress_context__


@pytest.mark.parametrize("name", sorted(BAD_DATA))
def test_wrong_entries_raise_one_value_error_naming_the_file_and_the_entry(
    tmp_path: Path, name: str
) -> None:
    data, field = BAD_DATA[name]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))  # no digest: the checks alone must refuse it
    with pytest.raises(ValueError, match=field) as exc:
        Mission.from_json(path)
    assert str(path) in str(exc.value)


def test_invalid_utf8_is_refused_naming_the_file_and_a_missing_file_is_an_os_error(
    tmp_path: Path,
) -> None:
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"waypoints": [[0.0, 0.0], [1.0, 1.0]], "method": "\xe9"}')
    with pytest.raises(ValueError, match="utf-8") as exc:
        Mission.from_json(path)
    assert str(path) in str(exc.value)
    with pytest.raises(FileNotFoundError):
        Mission.from_json(tmp_path / "missing.json")


def test_constructing_a_mission_beyond_the_coordinate_bound_is_refused() -> None:
    with pytest.raises(ValueError, match="within"):
        Mission(np.array([[0.0, 0.0], [0.0, 2e4]]), 1.0)
    edge = Mission(np.array([[0.0, 0.0], [0.0, MAX_COORDINATE]]), 1.0)
    assert edge.waypoints[1, 1] == MAX_COORDINATE


_EDIT = st.tuples(
    st.sampled_from(["replace", "insert", "delete"]),
    st.floats(0.0, 1.0, exclude_max=True),
    st.integers(0, 255),
)


@pytest.fixture(scope="module")
def valid_file(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, bytes]:
    path = tmp_path_factory.mktemp("missions") / "valid.json"
    _mission().to_json(path)
    return path, path.read_bytes()


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(edits=st.lists(_EDIT, min_size=1, max_size=4), cut=st.none() | st.floats(0.0, 1.0))
def test_any_byte_corruption_raises_a_value_error_naming_the_file_or_loads_identically(
    valid_file: tuple[Path, bytes],
    edits: list[tuple[str, float, int]],
    cut: float | None,
) -> None:
    path, raw = valid_file
    b = bytearray(raw)
    for kind, where, byte in edits:
        i = int(where * len(b))
        if kind == "replace" and b:
            b[i] = byte
        elif kind == "insert":
            b.insert(i, byte)
        elif b:
            del b[i]
    if cut is not None:
        b = b[: int(cut * len(b))]
    bad = path.with_name("corrupt.json")
    bad.write_bytes(bytes(b))
    try:
        loaded = Mission.from_json(bad)
    except ValueError as exc:
        assert str(bad) in str(exc)
        return
    assert _same(loaded, _mission())


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"v_r": 1e9}, "v_r"),
        ({"d_r": 1e9}, "d_r"),
        ({"start": (2e4, 0.0)}, "start"),
        ({"end": (0.0, float("nan"))}, "end"),
    ],
)
def test_planning_problems_beyond_the_mission_coordinate_bound_are_refused(
    kwargs: dict[str, object], field: str
) -> None:
    from auv_gym.planning.objective import check_problem

    args: dict[str, object] = {
        "start": (0.0, 0.0),
        "end": (1.0, 0.0),
        "n": 5,
        "d_r": 0.3,
        "v_r": 2.0,
    }
    check_problem(**args)  # type: ignore[arg-type]
    args.update(kwargs)
    with pytest.raises(ValueError, match=field):
        check_problem(**args)  # type: ignore[arg-type]
