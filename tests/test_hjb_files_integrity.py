"""HJB and leg files: the checksum covers every member's ``.npy`` header (dtype and its
byte order, Fortran order, shape), and a path that cannot be read as a regular file is
one ``ValueError`` naming it and the OS reason (``FileNotFoundError`` only when there is
no file). Before, flipping ``'<f8'`` to ``'>f8'`` in the header of ``r``, ``phi``,
``history`` or ``thetas`` loaded garbage without an error, and a FIFO, a folder or a name
too long gave ``FileNotFoundError`` or a raw ``OSError``."""

from __future__ import annotations

import ast
import errno
import io
import json
import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_loaders_leg import _members, _zip

from auv_gym.fields import UncertaintyField
from auv_gym.hjb import HJBConfig, HJBSolution, LegSolution, solve_hjb
from auv_gym.hjb.world.solver import solve_leg
from auv_gym.npz_archive import npz_checksum

SMALL = HJBConfig(n_r=8, n_phi=8, n_controls=5)


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("valid")
    leg = solve_leg(HJBConfig(), (0.0, 0.0), (0.2, 0.0), h=0.05, n_theta=8, margin=0.25)
    lon, lat = np.linspace(-125.0, -122.0, 7), np.linspace(35.0, 38.0, 5)
    land = np.zeros((5, 7), bool)
    land[:, -1] = True
    UncertaintyField(lon, lat, np.add.outer(lat, lon) ** 2, land).to_npz(root / "field.npz")
    return {
        "hjb": solve_hjb(SMALL).save(root / "hjb.npz"),
        "leg": leg.save(root / "leg.npz"),
        "field": root / "field.npz",
    }


LOADERS: dict[str, Callable[[Path], Any]] = {
    "hjb": HJBSolution.load,
    "leg": LegSolution.load,
    "field": UncertaintyField.from_npz,
}


def _edit_header(npy: bytes, edit: Callable[[dict[str, Any]], None]) -> bytes:
    """The ``.npy`` member ``npy`` with its header dict edited and the data bytes kept."""
    fp = io.BytesIO(npy)
    version = np.lib.format.read_magic(fp)
    assert version == (1, 0)
    (hlen,) = np.frombuffer(fp.read(2), dtype="<u2")
    header = ast.literal_eval(fp.read(int(hlen)).decode("latin1"))
    data = fp.read()
    edit(header)
    if header.pop("skip", False):
        return npy
    out = io.BytesIO()
    np.lib.format.write_array_header_1_0(out, header)
    return out.getvalue() + data


def _flip_order(h: dict[str, Any]) -> None:
    descr = h["descr"]
    h["descr"] = (">" if descr[0] == "<" else "<") + descr[1:]
    h["skip"] = descr[0] == "|"  # one-byte items have no byte order


def _set_fortran(h: dict[str, Any]) -> None:
    h["fortran_order"] = not h["fortran_order"]


def _reshape(h: dict[str, Any]) -> None:
    shape = tuple(h["shape"])
    h["shape"] = (1, *shape) if len(shape) < 2 else shape[::-1]


HEADER_EDITS = {"byte order flipped": _flip_order, "fortran_order flipped": _set_fortran,
                "shape changed": _reshape}  # fmt: skip


def _member_names(path: Path) -> list[str]:
    return sorted(_members(path.read_bytes()))


@pytest.mark.parametrize("kind", ["hjb", "leg", "field"])
@pytest.mark.parametrize("edit", sorted(HEADER_EDITS))
def test_an_edited_header_of_any_member_is_one_value_error_naming_the_file(
    tmp_path: Path, files: dict[str, Path], kind: str, edit: str
) -> None:
    """Field files too, since write_field_npz stores the same checksum."""
    raw = files[kind].read_bytes()
    for member in _member_names(files[kind]):
        m = _members(raw)
        edited = _edit_header(m[member], HEADER_EDITS[edit])
        if edited == m[member]:
            continue
        m[member] = edited
        bad = tmp_path / f"{kind}_{member.replace('.', '_')}.npz"
        bad.write_bytes(_zip(m))
        with pytest.raises(ValueError, match=bad.name) as info:
            LOADERS[kind](bad)
        assert "Traceback" not in str(info.value), member


@pytest.mark.parametrize("kind", ["hjb", "leg", "field"])
def test_an_unedited_rezip_still_loads(tmp_path: Path, files: dict[str, Path], kind: str) -> None:
    """The header edit above is what is refused: the same members re-zipped load."""
    same = tmp_path / "same.npz"
    same.write_bytes(_zip(_members(files[kind].read_bytes())))
    a, b = LOADERS[kind](files[kind]), LOADERS[kind](same)
    name = "values" if kind == "field" else "value"
    np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_a_field_file_without_checksum_still_loads_in_either_byte_order(tmp_path: Path) -> None:
    """Field files of other tools (and the shipped default) have no checksum: they are
    read as before, big-endian data included."""
    lon, lat = np.linspace(-125.0, -122.0, 7), np.linspace(35.0, 38.0, 5)
    vals = np.add.outer(lat, lon) ** 2
    meta = np.array(json.dumps({"name": "other tool"}))
    np.savez(
        tmp_path / "big.npz", lon=lon.astype(">f8"), lat=lat, values=vals.astype(">f8"), meta=meta
    )
    f = UncertaintyField.from_npz(tmp_path / "big.npz")
    np.testing.assert_array_equal(f.values, vals)
    assert UncertaintyField.default().values.shape == (241, 201)


def test_an_old_leg_file_with_a_flipped_header_is_refused_and_an_intact_one_reads(
    tmp_path: Path, files: dict[str, Path]
) -> None:
    """Version-2 files (checksum without dtype) still read, their error estimate as NaN;
    a header edit in one is refused although its old checksum cannot see it."""
    leg = LegSolution.load(files["leg"])
    data = leg._payload()
    meta = json.loads(str(data["meta_json"]))
    meta["format_version"] = 2
    data["meta_json"] = np.array(json.dumps(meta, sort_keys=True))
    names = ("config_json", "meta_json", "xs", "ys", "thetas", "value", "control", "history")
    data["checksum"] = np.array(npz_checksum(data, names))
    old = tmp_path / "v2.npz"
    np.savez(old, **data)  # type: ignore[arg-type]
    back = LegSolution.load(old)
    np.testing.assert_array_equal(back.value, leg.value)
    assert np.isnan(back.error_bound)
    m = _members(old.read_bytes())
    m["thetas.npy"] = _edit_header(m["thetas.npy"], _flip_order)
    flipped = tmp_path / "v2_flipped.npz"
    flipped.write_bytes(_zip(m))
    with pytest.raises(ValueError, match="v2_flipped.npz.*thetas"):
        LegSolution.load(flipped)


def test_a_version_1_hjb_file_is_refused_naming_the_versions(
    tmp_path: Path, files: dict[str, Path]
) -> None:
    m = _members(files["hjb"].read_bytes())
    data = {k[:-4]: np.load(io.BytesIO(v)) for k, v in m.items()}
    meta = json.loads(str(data["meta_json"]))
    meta["format_version"] = 1
    data["meta_json"] = np.array(json.dumps(meta, sort_keys=True))
    names = ("config_json", "meta_json", "r", "phi", "value", "control", "history")
    data["checksum"] = np.array(npz_checksum(data, names))
    old = tmp_path / "v1.npz"
    np.savez(old, **data)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="v1.npz has format version 1.*reads version 2"):
        HJBSolution.load(old)


# -- paths that cannot be read -------------------------------------------------------------
def _load_in_thread(load: Callable[[Path], Any], path: Path) -> BaseException | None:
    """Run ``load(path)`` with a 20 s limit (a FIFO must not block); its exception."""
    out: list[BaseException | None] = []

    def run() -> None:
        try:
            load(path)
            out.append(None)
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            out.append(exc)

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(20.0)
    if worker.is_alive():  # unblock it, then fail
        with open(path, "wb"):
            pass
        pytest.fail(f"loading {path} blocked")
    return out[0]


@pytest.mark.parametrize("kind", ["hjb", "leg"])
def test_unreadable_paths_are_one_value_error_with_the_path_and_the_reason(
    tmp_path: Path, kind: str
) -> None:
    load = LOADERS[kind]
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    folder = tmp_path / "folder.npz"
    folder.mkdir()
    loop = tmp_path / "loop.npz"
    loop.symlink_to(loop)
    cases = {
        fifo: "FIFO",
        folder: "folder",
        tmp_path / ("x" * 300 + ".npz"): "too long",
        loop: "symbolic links",
    }
    for path, reason in cases.items():
        exc = _load_in_thread(load, path)
        assert isinstance(exc, ValueError) and type(exc) is ValueError, (path, exc)
        assert path.name in str(exc) and reason in str(exc), str(exc)
    missing = _load_in_thread(load, tmp_path / "none" / "missing.npz")
    assert isinstance(missing, FileNotFoundError) and "missing.npz" in str(missing)


@pytest.mark.parametrize("kind", ["hjb", "leg"])
def test_permission_denied_is_a_value_error_with_the_path_and_the_reason(
    tmp_path: Path, files: dict[str, Path], kind: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Tests run as root here, which chmod cannot stop: the open is made to fail as it
    does for another user (EACCES), and EIO likewise."""
    real_open = os.open
    for code in (errno.EACCES, errno.EIO):

        def denied(path: Any, flags: int, *args: Any, code: int = code) -> int:
            if os.fspath(path) == os.fspath(files[kind]):
                raise OSError(code, os.strerror(code), os.fspath(path))
            return real_open(path, flags, *args)

        monkeypatch.setattr(os, "open", denied)
        with pytest.raises(ValueError, match=f"{files[kind].name}.*{os.strerror(code)}"):
            LOADERS[kind](files[kind])
        monkeypatch.setattr(os, "open", real_open)
    LOADERS[kind](files[kind])


@pytest.mark.parametrize("kind", ["hjb", "leg"])
def test_a_path_of_the_wrong_type_is_a_type_error_naming_the_argument(
    files: dict[str, Path], kind: str
) -> None:
    for bad in (None, 3, os.fsencode(files[kind])):
        with pytest.raises(TypeError, match="path must be a str or os.PathLike"):
            LOADERS[kind](bad)  # type: ignore[arg-type]
    LOADERS[kind](str(files[kind]))


def test_a_config_of_the_wrong_type_is_a_type_error_naming_it(files: dict[str, Path]) -> None:
    """It was an AttributeError from deep inside the config comparison."""
    for bad in ("SMALL", SMALL.to_dict()):
        with pytest.raises(TypeError, match="config must be None or an HJBConfig"):
            HJBSolution.load(files["hjb"], config=bad)  # type: ignore[arg-type]


def _resealed(src: Path, dst: Path, cls: Any, **arrays: np.ndarray) -> Path:
    """``src`` with some arrays replaced and a valid checksum (a file a writer could make)."""
    with np.load(src, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files if k != "checksum"}
    data.update(arrays)
    data["checksum"] = np.array(cls._checksum(data))
    np.savez_compressed(dst, **data)  # type: ignore[arg-type]
    return dst


def test_axes_that_are_not_the_grid_are_refused_behind_a_valid_checksum(
    tmp_path: Path, files: dict[str, Path]
) -> None:
    """Before, only their shapes were checked: a file whose r, phi, xs or thetas had been
    rewritten loaded with those axes."""
    sol = HJBSolution.load(files["hjb"])
    leg = LegSolution.load(files["leg"])
    xs = leg.xs.copy()
    xs[2] += 0.3 * leg.h
    cases = [
        (HJBSolution, files["hjb"], {"r": sol.r * 1.01}, "r is not the grid"),
        (HJBSolution, files["hjb"], {"phi": sol.phi + 0.01}, "phi is not the grid"),
        (LegSolution, files["leg"], {"xs": xs}, "xs is not an axis"),
        (LegSolution, files["leg"], {"thetas": leg.thetas + 0.05}, "thetas are not"),
    ]
    for k, (cls, src, arrays, match) in enumerate(cases):
        bad = _resealed(src, tmp_path / f"axes{k}.npz", cls, **arrays)
        with pytest.raises(ValueError, match=f"axes{k}.npz.*{match}"):
            cls.load(bad)
    same = _resealed(files["leg"], tmp_path / "same.npz", LegSolution)  # the check passes
    np.testing.assert_array_equal(LegSolution.load(same).xs, leg.xs)
