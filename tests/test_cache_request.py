"""The caches use a file only if it holds what was asked for. A valid leg file of another
leg (target, current key, resolution, config) copied to the requested leg's path, and an
HJB file that is valid but not the solver's output for the config (tables saved under
another method name, a control or residual edited behind a recomputed checksum), are
reported in one line on stderr and replaced by a fresh solve. Before, both were returned
as the requested solution."""

from __future__ import annotations

import io
import json
import shutil
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import auv_gym.hjb.relative.cache as cache
from auv_gym.hjb import HJBConfig, HJBSolution, load_or_solve, solve_hjb
from auv_gym.hjb.relative.cache import cache_path, not_a_solution
from auv_gym.hjb.world.cache import leg_cache_path, load_or_solve_leg
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.hjb.world.solver import solve_leg

PHYS = HJBConfig()
RES: dict[str, Any] = {"h": 0.05, "n_theta": 8, "margin": 0.25}
START, TARGET = (0.0, 0.0), (0.2, 0.0)


def _drift(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.full_like(x, 0.03), np.zeros_like(y)


#: Requests that differ from ``(PHYS, START, TARGET, no current, RES)`` in one input.
OTHER: dict[str, dict[str, Any]] = {
    "target": {"target": (0.3, 0.1)},
    "start": {"start": (0.05, -0.05)},
    "current key": {"current": _drift, "current_key": "uniform 0.03"},
    "n_theta": {"n_theta": 16},
    "config": {"config": PHYS.replace(epsilon=0.2)},
}


def _request(change: dict[str, Any]) -> dict[str, Any]:
    base: dict[str, Any] = {"config": PHYS, "start": START, "target": TARGET, **RES}
    return {**base, **change}


@pytest.fixture(scope="module")
def leg_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The cache file of the base request, made by the cache itself."""
    folder = tmp_path_factory.mktemp("legs")
    load_or_solve_leg(PHYS, START, TARGET, cache_dir=folder, **RES)
    return leg_cache_path(PHYS, START, TARGET, "none", cache_dir=folder, **RES)


def _leg_path(req: dict[str, Any], folder: Path) -> Path:
    kw = {k: req[k] for k in ("h", "n_theta", "margin")}
    key = req.get("current_key") or "none"
    return leg_cache_path(req["config"], req["start"], req["target"], key, cache_dir=folder, **kw)


@pytest.mark.parametrize("field", sorted(OTHER))
def test_a_leg_file_of_another_leg_at_the_path_is_re_solved_and_reported(
    tmp_path: Path, leg_file: Path, field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    req = _request(OTHER[field])
    path = _leg_path(req, tmp_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(leg_file, path)
    capsys.readouterr()
    got = load_or_solve_leg(cache_dir=tmp_path, **req)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another leg" in err[0] and str(path) in err[0], err
    solve_kw = {k: v for k, v in req.items() if k != "current_key"}
    fresh = solve_leg(**solve_kw)
    np.testing.assert_array_equal(got.value, fresh.value)
    np.testing.assert_array_equal(got.target, np.asarray(req["target"]))
    assert got.current_key == req.get("current_key", "none")
    on_disk = LegSolution.load(path)  # replaced by the requested leg
    np.testing.assert_array_equal(on_disk.value, fresh.value)
    capsys.readouterr()
    load_or_solve_leg(cache_dir=tmp_path, **req)  # now a plain cache hit: nothing said
    assert capsys.readouterr().err == ""


def test_the_requested_leg_is_a_silent_cache_hit(
    leg_file: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import auv_gym.hjb.world.cache as world_cache

    def fail(*args: object, **kwargs: object) -> None:
        raise AssertionError("re-solved although cached")

    monkeypatch.setattr(world_cache, "solve_leg", fail)
    capsys.readouterr()
    leg = load_or_solve_leg(PHYS, START, TARGET, cache_dir=leg_file.parent, **RES)
    assert capsys.readouterr().err == "" and leg.n_theta == RES["n_theta"]


# -- the relative HJB cache ------------------------------------------------------------------
SMALL = HJBConfig(n_r=10, n_phi=8, n_controls=5)


def _archive(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def _reseal(path: Path, data: dict[str, np.ndarray]) -> None:
    """Write ``data`` with a valid checksum (a file the writer could have produced)."""
    data = {k: v for k, v in data.items() if k != "checksum"}
    data["checksum"] = np.array(HJBSolution._checksum(data))
    buf = io.BytesIO()
    np.savez_compressed(buf, **data)  # type: ignore[arg-type]
    path.write_bytes(buf.getvalue())
    with zipfile.ZipFile(path) as zf:  # still a valid file of this config
        assert zf.testzip() is None
    HJBSolution.load(path, config=SMALL)


def _edit_control(d: dict[str, np.ndarray]) -> None:
    d["control"] = np.ascontiguousarray(-d["control"][:, ::-1])  # a valid table, the wrong one
    d["control"][2, 3] = 1.0 if d["control"][2, 3] < 1.0 else -1.0


def _edit_residual(d: dict[str, np.ndarray]) -> None:
    meta = json.loads(str(d["meta_json"]))
    meta["residual"] = 0.0
    d["value"] = d["value"] * 0.9  # a scaled value table, its residual claimed 0
    d["meta_json"] = np.array(json.dumps(meta, sort_keys=True))


def _edit_method(d: dict[str, np.ndarray]) -> None:
    meta = json.loads(str(d["meta_json"]))
    meta["method"] = "given"
    d["meta_json"] = np.array(json.dumps(meta, sort_keys=True))


EDITS = {"control table edited": _edit_control, "value table scaled": _edit_residual,
         "method 'given'": _edit_method}  # fmt: skip


@pytest.mark.parametrize("edit", sorted(EDITS))
def test_an_hjb_file_that_is_not_the_solvers_output_is_re_solved_and_reported(
    tmp_path: Path, edit: str, capsys: pytest.CaptureFixture[str]
) -> None:
    reference = solve_hjb(SMALL)
    path = cache_path(SMALL, tmp_path)
    reference.save(path)
    data = _archive(path)
    EDITS[edit](data)
    _reseal(path, data)
    capsys.readouterr()
    got = load_or_solve(SMALL, cache_dir=tmp_path)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "re-solving" in err[0] and str(path) in err[0], err
    np.testing.assert_array_equal(got.value, reference.value)
    np.testing.assert_array_equal(got.control, reference.control)
    assert not_a_solution(HJBSolution.load(path)) is None  # replaced on disk


def test_tables_saved_with_from_tables_are_not_a_cached_solution(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    made_up = HJBSolution.from_tables(SMALL, np.ones((11, 8)), np.zeros((11, 8)))
    path = made_up.save(cache_path(SMALL, tmp_path))
    got = load_or_solve(SMALL, cache_dir=tmp_path)
    assert "re-solving" in capsys.readouterr().err
    np.testing.assert_array_equal(got.value, solve_hjb(SMALL).value)
    assert HJBSolution.load(path).method == "policy_iteration"


def test_an_hjb_file_of_another_config_at_the_path_is_re_solved(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = solve_hjb(SMALL.replace(sigma=0.08))
    path = other.save(cache_path(SMALL, tmp_path))
    got = load_or_solve(SMALL, cache_dir=tmp_path)
    assert "another config" in capsys.readouterr().err and got.config == SMALL
    assert HJBSolution.load(path).config == SMALL


@pytest.mark.parametrize("method", ["policy_iteration", "value_iteration", "gauss_seidel"])
def test_every_solvers_output_is_a_silent_cache_hit(
    tmp_path: Path, method: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    cfg = SMALL.replace(tol=1e-6)
    first = load_or_solve(cfg, method=method, cache_dir=tmp_path)

    def fail(*args: object, **kwargs: object) -> None:
        raise AssertionError("re-solved although cached")

    monkeypatch.setattr(cache, "solve_hjb", fail)
    capsys.readouterr()
    again = load_or_solve(cfg, cache_dir=tmp_path)
    assert capsys.readouterr().err == "" and again.method == method
    np.testing.assert_array_equal(again.value, first.value)


def test_a_cache_folder_name_too_long_still_solves_and_says_why_it_cannot_cache(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Before, ``path.is_file()`` raised the OSError (ENAMETOOLONG) out of both caches."""
    folder = tmp_path / ("c" * 300)
    sol = load_or_solve(SMALL, cache_dir=folder)
    np.testing.assert_array_equal(sol.value, solve_hjb(SMALL).value)
    assert "could not cache" in capsys.readouterr().err
    leg = load_or_solve_leg(PHYS, START, TARGET, cache_dir=folder, **RES)
    assert leg.n_theta == RES["n_theta"] and "could not cache" in capsys.readouterr().err
