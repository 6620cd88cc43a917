"""HJB solution files: save/load round trip, every kind of damage refused with one
``ValueError`` naming the file, and the cache re-solving over a damaged file."""

from __future__ import annotations

import json
import math
import time
import tracemalloc
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_loaders_damage import (
    _BYTE_DAMAGE,
    _corrupt_deflate,
    _extra_member,
    _huge_header,
    _truncate,
)

import auv_gym.hjb.relative.cache as cache
from auv_gym.hjb import HJBConfig, HJBSolution, load_or_solve, solve_hjb
from auv_gym.hjb.relative.cache import cache_path

SMALL = HJBConfig(n_r=24, n_phi=16, n_controls=21)


@pytest.fixture(scope="module")
def small() -> HJBSolution:
    return solve_hjb(SMALL)


def test_save_load_round_trip(tmp_path: Path, small: HJBSolution) -> None:
    path = small.save(tmp_path / "sol.npz")
    back = HJBSolution.load(path, config=SMALL)
    assert back.config == small.config and back.method == small.method
    assert back.iterations == small.iterations and back.residual == small.residual
    for name in ("r", "phi", "value", "control", "history"):
        np.testing.assert_array_equal(getattr(back, name), getattr(small, name))
    with np.load(path, allow_pickle=False) as npz:  # readable without pickle
        assert "config_json" in npz.files
    assert [p.name for p in tmp_path.iterdir()] == ["sol.npz"]  # no temp files left


def test_load_refuses_another_config_and_damaged_files(tmp_path: Path, small: HJBSolution) -> None:
    path = small.save(tmp_path / "sol.npz")
    with pytest.raises(ValueError, match="another config.*sigma"):
        HJBSolution.load(path, config=SMALL.replace(sigma=0.25))
    with pytest.raises(FileNotFoundError):
        HJBSolution.load(tmp_path / "missing.npz")
    raw = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError, match="damaged"):
        HJBSolution.load(tmp_path / "cut.npz")
    (tmp_path / "text.npz").write_text("not an archive")
    with pytest.raises(ValueError, match="damaged"):
        HJBSolution.load(tmp_path / "text.npz")
    # A well-formed archive whose table was altered after saving: the checksum catches it.
    with np.load(path, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    data["value"] = data["value"] + 1e-9
    np.savez(tmp_path / "edited.npz", **data)
    with pytest.raises(ValueError, match="checksum"):
        HJBSolution.load(tmp_path / "edited.npz")
    # A member missing entirely.
    with zipfile.ZipFile(tmp_path / "partial.npz", "w") as zf:
        zf.writestr("value.npy", b"")
    with pytest.raises(ValueError, match="damaged"):
        HJBSolution.load(tmp_path / "partial.npz")


def _archive(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def _write_archive(path: Path, data: dict[str, np.ndarray], *, reseal: bool) -> Path:
    """Write ``data`` as an ``.npz``; ``reseal`` recomputes the checksum (a forged file that
    passes it, to reach the checks behind it)."""
    data = dict(data)
    if reseal:
        body = {k: v for k, v in data.items() if k != "checksum"}
        data["checksum"] = np.array(HJBSolution._checksum(body))
    np.savez(path, **data)  # type: ignore[arg-type]
    return path


def _meta(data: dict[str, np.ndarray]) -> dict[str, Any]:
    out: dict[str, Any] = json.loads(str(data["meta_json"].item()))
    return out


_DAMAGE: dict[str, tuple[Any, bool, str]] = {
    # name: (edit of the archive's members, reseal the checksum, expected message)
    "meta is a JSON list": (
        lambda d: d.update(meta_json=np.array("[1, 2]")),
        False,
        "meta_json is not a JSON object",
    ),
    "meta is a JSON number": (
        lambda d: d.update(meta_json=np.array("3")),
        False,
        "meta_json is not a JSON object",
    ),
    "meta is not JSON": (
        lambda d: d.update(meta_json=np.array("{bad")),
        False,
        "meta_json is not valid JSON",
    ),
    "meta is not a string": (
        lambda d: d.update(meta_json=np.arange(3.0)),
        False,
        "meta_json is not a string",
    ),
    "config is a JSON list": (
        lambda d: d.update(config_json=np.array("[]")),
        False,
        "config_json is not a JSON object",
    ),
    "no history member": (lambda d: d.pop("history"), False, r"missing member\(s\) \['history'\]"),
    "no checksum member": (
        lambda d: d.pop("checksum"),
        False,
        r"missing member\(s\) \['checksum'\]",
    ),
    "meta lacks method": (
        lambda d: d.update(
            meta_json=np.array(json.dumps({k: v for k, v in _meta(d).items() if k != "method"}))
        ),
        True,
        "lacks the field 'method'",
    ),
    "iterations is a string": (
        lambda d: d.update(meta_json=np.array(json.dumps(dict(_meta(d), iterations="7")))),
        True,
        "'iterations' has type str",
    ),
    "value has the wrong shape": (
        lambda d: d.update(value=d["value"][:-1]),
        True,
        "value must have shape",
    ),
    "control is not float": (
        lambda d: d.update(control=d["control"].astype(str)),
        True,
        "control is not a float array",
    ),
    "config has an unknown field": (
        lambda d: d.update(config_json=np.array(json.dumps({"bogus": 1}))),
        True,
        "config_json is not a valid HJBConfig",
    ),
}


@pytest.mark.parametrize("kind", list(_DAMAGE))
def test_load_names_each_kind_of_damaged_file_with_a_value_error(
    tmp_path: Path, small: HJBSolution, kind: str
) -> None:
    edit, reseal, message = _DAMAGE[kind]
    data = _archive(small.save(tmp_path / "sol.npz"))
    edit(data)
    bad = _write_archive(tmp_path / "bad.npz", data, reseal=reseal)
    with pytest.raises(ValueError, match=message) as info:
        HJBSolution.load(bad, config=SMALL)
    assert str(bad) in str(info.value) and "damaged" in str(info.value)


def test_load_names_fields_a_file_config_lacks(tmp_path: Path, small: HJBSolution) -> None:
    data = _archive(small.save(tmp_path / "sol.npz"))
    stored = json.loads(str(data["config_json"].item()))
    del stored["sigma"]  # falls back to the default sigma, which is not SMALL's below
    data["config_json"] = np.array(json.dumps(stored, sort_keys=True))
    bad = _write_archive(tmp_path / "bad.npz", data, reseal=True)
    with pytest.raises(ValueError, match=r"another config.*'sigma': \('<missing>', 0\.25\)"):
        HJBSolution.load(bad, config=SMALL.replace(sigma=0.25))


def test_cache_re_solves_over_a_file_whose_meta_is_not_an_object(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = HJBConfig(n_r=10, n_phi=8)
    path = cache_path(cfg, tmp_path)
    data = _archive(solve_hjb(cfg).save(path))
    data["meta_json"] = np.array("[1, 2]")
    _write_archive(path, data, reseal=True)
    fresh = load_or_solve(cfg, cache_dir=tmp_path)
    assert "meta_json is not a JSON object" in capsys.readouterr().err
    assert fresh.config == cfg and math.isfinite(fresh.wall_time)
    assert HJBSolution.load(path, config=cfg).method == fresh.method  # replaced on disk


def test_cache_reuses_a_stored_solution_and_replaces_a_damaged_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path))
    cfg = HJBConfig(n_r=10, n_phi=8)
    first = load_or_solve(cfg)
    path = cache_path(cfg)
    assert path.is_file() and path.parent == tmp_path / "hjb"
    assert cache_path(cfg.replace(sigma=0.06)) != path

    def fail(*args: object, **kwargs: object) -> None:
        raise AssertionError("re-solved although cached")

    monkeypatch.setattr(cache, "solve_hjb", fail)
    again = load_or_solve(cfg)
    np.testing.assert_array_equal(again.value, first.value)
    monkeypatch.undo()
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path))
    path.write_bytes(b"garbage")
    fresh = load_or_solve(cfg)
    np.testing.assert_allclose(fresh.value, first.value, atol=1e-12)
    assert HJBSolution.load(path, config=cfg).config == cfg
    assert math.isfinite(fresh.wall_time)


@pytest.mark.parametrize("kind", list(_BYTE_DAMAGE))
def test_load_refuses_byte_level_damage_with_one_value_error_naming_the_file(
    tmp_path: Path, small: HJBSolution, kind: str
) -> None:
    good = small.save(tmp_path / "sol.npz")
    bad = _BYTE_DAMAGE[kind](good, tmp_path / "bad.npz")
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(ValueError) as info:
            HJBSolution.load(bad, config=SMALL)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert type(info.value) is ValueError and str(bad) in str(info.value)
    assert peak < 20e6 and time.perf_counter() - t0 < 5.0  # nothing huge allocated or read


_RESEALED: dict[str, tuple[Callable[[dict[str, np.ndarray]], Any], str]] = {
    # name: (edit of the members, resealed with a valid checksum; expected message)
    "value is int64": (lambda d: d.update(value=d["value"].astype(np.int64)), "not a float"),
    "value is complex": (lambda d: d.update(value=d["value"] + 0j), "not a float"),
    "value holds NaN": (lambda d: d["value"].__setitem__((3, 2), np.nan), "value must be finite"),
    "value holds inf": (lambda d: d["value"].__setitem__((1, 0), np.inf), "value must be finite"),
    "control holds NaN": (lambda d: d["control"].__setitem__((2, 2), np.nan), r"\[-1, 1\]"),
    "control is 1.5": (lambda d: d["control"].__setitem__((2, 2), 1.5), r"\[-1, 1\]"),
    "residual overflows a float": (
        lambda d: d.update(meta_json=np.array(json.dumps(dict(_meta(d), residual=10**400)))),
        "int too large",
    ),
    "config claims a bigger grid": (
        lambda d: d.update(
            config_json=np.array(json.dumps(dict(json.loads(str(d["config_json"])), n_r=4000)))
        ),
        r"must have shape|not a valid HJBConfig",
    ),
}


@pytest.mark.parametrize("kind", list(_RESEALED))
def test_load_refuses_wrong_dtypes_and_non_finite_tables(
    tmp_path: Path, small: HJBSolution, kind: str
) -> None:
    edit, message = _RESEALED[kind]
    data = _archive(small.save(tmp_path / "sol.npz"))
    edit(data)
    bad = _write_archive(tmp_path / "bad.npz", data, reseal=True)
    with pytest.raises(ValueError, match=message) as info:
        HJBSolution.load(bad)
    assert type(info.value) is ValueError and str(bad) in str(info.value)


def test_load_refuses_a_pickled_object_member(tmp_path: Path, small: HJBSolution) -> None:
    data = _archive(small.save(tmp_path / "sol.npz"))
    data["history"] = np.array([{"a": 1}], dtype=object)
    bad = tmp_path / "bad.npz"
    np.savez(bad, **data)  # type: ignore[arg-type]  # numpy pickles object arrays
    with pytest.raises(ValueError, match="dtype object") as info:
        HJBSolution.load(bad)
    assert str(bad) in str(info.value)


def test_tables_holding_nan_cannot_make_a_solution() -> None:
    value = np.zeros((SMALL.n_r + 1, SMALL.n_phi))
    control = np.zeros_like(value)
    HJBSolution.from_tables(SMALL, value, control)  # finite: fine
    with pytest.raises(ValueError, match="value must be finite"):
        HJBSolution.from_tables(SMALL, np.where(value == 0, np.nan, value), control)
    control[4, 4] = np.nan
    with pytest.raises(ValueError, match="control"):
        HJBSolution.from_tables(SMALL, value, control)


_CACHE_DAMAGE = {
    "truncated": _truncate(lambda n: n // 2),
    "corrupt compressed data": _corrupt_deflate,
    "a non-.npy member": _extra_member,
    "a huge shape header": _huge_header,
    "encrypted flag set": _BYTE_DAMAGE["encrypted flag set"],
}


@pytest.mark.parametrize("kind", [*_CACHE_DAMAGE, "NaN in the value table"])
def test_cache_re_solves_over_each_kind_of_damaged_file_and_says_so_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str
) -> None:
    cfg = HJBConfig(n_r=10, n_phi=8)
    path = cache_path(cfg, tmp_path)
    reference = solve_hjb(cfg)
    reference.save(path)
    if kind in _CACHE_DAMAGE:
        damaged = _CACHE_DAMAGE[kind](path, tmp_path / "damaged.npz")
        path.write_bytes(damaged.read_bytes())
    else:
        data = _archive(path)
        data["value"][3, 3] = np.nan
        _write_archive(path, data, reseal=True)
    capsys.readouterr()
    fresh = load_or_solve(cfg, cache_dir=tmp_path)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "re-solving" in err[0] and str(path) in err[0]
    np.testing.assert_array_equal(fresh.value, reference.value)
    np.testing.assert_array_equal(fresh.control, reference.control)
    again = HJBSolution.load(path, config=cfg)  # replaced on disk by a valid file
    np.testing.assert_array_equal(again.value, reference.value)
    load_or_solve(cfg, cache_dir=tmp_path)
    assert capsys.readouterr().err == ""  # a valid file is reused silently
