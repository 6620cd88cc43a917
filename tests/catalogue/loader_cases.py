"""Catalogue, file loaders: the cases (damage in :mod:`catalogue.files`)."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from catalogue.core import ACCEPT, EITHER, REFUSE, Case, Wrong
from catalogue.files import NOT_FOUND, Damage, Fixtures, _meta, _reseal, _set, generic_damages

#: The archive classes, by their names in ``auv_gym.hjb``.
HJB_CLS = "HJBSolution"
LEG_CLS = "LegSolution"
#: Damage that leaves every member intact: refusing it or loading identically are both fine.
LOADS_IDENTICALLY = ("non-.npy member added",)


def _nan_at(a: np.ndarray) -> np.ndarray:
    b = np.array(a, dtype=np.float64)
    b.flat[b.size // 2] = np.nan
    return b


def _folder(p: Path) -> Path:
    p.mkdir(exist_ok=True)
    return p


def file_case(
    fx: Fixtures, area: str, kind: str, label: str, damage: Damage, load: Callable[[Path], Any],
    expect: str = REFUSE, suffix: str = ".npz",
) -> Case:  # fmt: skip
    """Load a damaged copy of ``kind``'s valid file; a refusal must name the file."""
    dst = fx.path(f"{area} {label}", suffix)
    return Case(area, label, expect, (dst.name,), lambda: load(fx.damaged(kind, damage, dst)))


def npz_cases(
    fx: Fixtures, area: str, kind: str, member: str, load: Callable[[Path], Any],
    specific: list[tuple[str, Damage]],
) -> list[Case]:  # fmt: skip
    out = [
        file_case(fx, area, kind, lb, d, load, EITHER if lb in LOADS_IDENTICALLY else REFUSE)
        for lb, d in [*generic_damages(member), *specific]
    ]
    out.append(
        file_case(
            fx,
            area,
            kind,
            "trailing bytes after the archive",
            lambda r: r + b"\0" * 7,
            load,
            EITHER,
        )
    )
    missing, folder = fx.root / f"missing_{kind}.npz", fx.root / f"folder_{kind}.npz"
    out.append(
        Case(area, "missing file", REFUSE, (missing.name,), lambda: load(missing), errors=NOT_FOUND)
    )
    out.append(
        Case(
            area,
            "a folder",
            REFUSE,
            (folder.name,),
            lambda: load(_folder(folder)),
            errors=NOT_FOUND,
        )
    )
    out.append(Case(area, "valid file", ACCEPT, (), lambda: load(fx.valid(kind))))
    return out


# --------------------------------------------------------------------------- HJB solution
def hjb_load(p: Path) -> Any:
    from auv_gym.hjb import HJBSolution

    sol = HJBSolution.load(p)
    if not (np.all(np.isfinite(sol.value)) and np.all(np.abs(sol.control) <= 1.0)):
        raise Wrong("loaded tables are not finite / controls outside [-1, 1]")
    return sol


def _hjb_specific() -> list[tuple[str, Damage]]:
    txt = lambda s: lambda d: d.__setitem__("meta_json", np.array(s))  # noqa: E731
    return [
        ("checksum altered", _reseal(HJB_CLS, lambda d: None)),  # resealed: must still load
        ("checksum text changed", _set_raw("checksum", "0" * 64)),
        ("meta_json not JSON", _reseal(HJB_CLS, txt("{not json"))),
        ("meta_json null", _reseal(HJB_CLS, txt("null"))),
        ("meta_json a list", _reseal(HJB_CLS, txt("[1, 2]"))),
        ("format_version 99", _reseal(HJB_CLS, _meta("format_version", 99))),
        ("iterations a str", _reseal(HJB_CLS, _meta("iterations", "many"))),
        ("NaN in value (resealed)", _reseal(HJB_CLS, _set("value", _nan_at))),
        ("NaN in control (resealed)", _reseal(HJB_CLS, _set("control", _nan_at))),
        ("control 5 (resealed)", _reseal(HJB_CLS, _set("control", lambda a: np.full_like(a, 5.0)))),
        ("value wrong shape (resealed)", _reseal(HJB_CLS, _set("value", lambda a: a[:-1]))),
        ("config_json sigma=-1 (resealed)", _reseal(HJB_CLS, _cfg_edit("sigma", -1.0))),
        ("config_json unknown field (resealed)", _reseal(HJB_CLS, _cfg_edit("bogus", 1))),
        ("r reversed (resealed)", _reseal(HJB_CLS, _set("r", lambda a: a[::-1].copy()))),
        ("phi + pi (resealed)", _reseal(HJB_CLS, _set("phi", lambda a: a + np.pi))),
    ]


def _set_raw(key: str, value: Any) -> Damage:
    """Replace one member without resealing (the checksum no longer matches)."""
    import io

    def damage(raw: bytes) -> bytes:
        with np.load(io.BytesIO(raw), allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
        data[key] = np.array(value)
        buf = io.BytesIO()
        np.savez_compressed(buf, **data)  # type: ignore[arg-type]
        return buf.getvalue()

    return damage


def _cfg_edit(key: str, value: Any) -> Callable[[dict[str, np.ndarray]], None]:
    def edit(d: dict[str, np.ndarray]) -> None:
        cfg = json.loads(str(d["config_json"].item()))
        cfg[key] = value
        d["config_json"] = np.array(json.dumps(cfg))

    return edit


def hjb_cases(fx: Fixtures) -> list[Case]:
    area = "file-hjb"
    spec = _hjb_specific()
    out = npz_cases(fx, area, "hjb", "value.npy", hjb_load, spec[1:])
    out.append(file_case(fx, area, "hjb", "resealed unchanged", spec[0][1], hjb_load, ACCEPT))

    def other_config() -> Any:
        from auv_gym.hjb import HJBConfig, HJBSolution

        return HJBSolution.load(
            fx.valid("hjb"), config=HJBConfig(n_r=8, n_phi=8, n_controls=5, sigma=0.25)
        )

    out.append(Case(area, "load for another config", REFUSE, ("sigma",), other_config))
    for label, damage in [generic_damages("value.npy")[i] for i in (1, 6, 7, 10, 13, 16)] + [
        spec[7]
    ]:
        out.append(cache_over(fx, label, damage))
    return out


def cache_file(config: Any, folder: Path) -> Path:
    """The file ``load_or_solve(config)`` caches in the empty ``folder`` (found by its
    effect, not by the cache's private naming)."""
    from auv_gym.hjb import load_or_solve

    load_or_solve(config, cache_dir=folder)
    (path,) = Path(folder).rglob("*.npz")
    return path


def cache_over(fx: Fixtures, label: str, damage: Damage) -> Case:
    """``load_or_solve`` must re-solve over a damaged cache file and replace it."""

    def run() -> None:
        from auv_gym.hjb import HJBConfig, default_cache_dir, load_or_solve, solve_hjb

        cfg = HJBConfig(n_r=8, n_phi=8, n_controls=5)
        old = os.environ.get("AUV_GYM_CACHE")
        os.environ["AUV_GYM_CACHE"] = str(_folder(fx.path(f"cache {label}", "")))
        try:
            path = cache_file(cfg, default_cache_dir())
            path.write_bytes(damage(fx.valid("hjb").read_bytes()))
            sol = load_or_solve(cfg)
            if not np.allclose(sol.value, solve_hjb(cfg).value, atol=1e-8):
                raise Wrong("load_or_solve over a damaged file returned another solution")
            hjb_load(path)  # the damaged file was replaced by a valid one
        finally:
            os.environ.pop("AUV_GYM_CACHE", None) if old is None else os.environ.update(
                AUV_GYM_CACHE=old
            )

    return Case("file-hjb-cache", f"cache re-solves over: {label}", ACCEPT, (), run)


# --------------------------------------------------------------------------- field, leg
def field_load(p: Path) -> Any:
    from auv_gym.fields import UncertaintyField

    f = UncertaintyField.from_npz(p)
    if not np.all(np.isfinite(f.values)):
        raise Wrong("loaded field holds non-finite values")
    return f


def field_cases(fx: Fixtures) -> list[Case]:
    spec: list[tuple[str, Damage]] = [
        ("NaN at a sea node", _set_raw("values", _nan_at(np.ones((5, 7))))),
        ("values wrong shape", _set_raw("values", np.ones((4, 7)))),
        ("lon not increasing", _set_raw("lon", np.linspace(-122, -125, 7))),
        ("lon NaN", _set_raw("lon", [np.nan] * 7)),
        ("meta not JSON", _set_raw("meta", "{oops")), ("meta a list", _set_raw("meta", "[1]")),
        ("land wrong shape", _set_raw("land", np.zeros((2, 2), bool))),
        ("values strings", _set_raw("values", np.full((5, 7), "x"))),
    ]  # fmt: skip
    return npz_cases(fx, "file-field", "field", "values.npy", field_load, spec)


def leg_load(p: Path) -> Any:
    from auv_gym.hjb import LegSolution

    leg = LegSolution.load(p)
    if not (np.all(np.isfinite(leg.value)) and np.all(np.isfinite(leg.control))):
        raise Wrong("loaded leg tables are not finite")
    return leg


def leg_cases(fx: Fixtures) -> list[Case]:
    spec: list[tuple[str, Damage]] = [
        ("checksum text changed", _set_raw("checksum", "0" * 64)),
        ("meta_json not JSON (resealed)", _reseal(LEG_CLS, lambda d: d.__setitem__("meta_json", np.array("{x")))),
        ("meta_json a list (resealed)", _reseal(LEG_CLS, lambda d: d.__setitem__("meta_json", np.array("[1]")))),
        ("format_version 99 (resealed)", _reseal(LEG_CLS, _meta("format_version", 99))),
        ("n_theta 1e400 (resealed)", _reseal(LEG_CLS, _meta("n_theta", float("inf")))),
        ("start a str (resealed)", _reseal(LEG_CLS, _meta("start", "origin"))),
        ("NaN in value (resealed)", _reseal(LEG_CLS, _set("value", _nan_at))),
        ("NaN in control (resealed)", _reseal(LEG_CLS, _set("control", _nan_at))),
        ("value wrong shape (resealed)", _reseal(LEG_CLS, _set("value", lambda a: a[:-1]))),
        ("config_json sigma=-1 (resealed)", _reseal(LEG_CLS, _cfg_edit("sigma", -1.0))),
        ("ys doubled (resealed)", _reseal(LEG_CLS, _set("ys", lambda a: 2.0 * a))),
        ("thetas reversed (resealed)", _reseal(LEG_CLS, _set("thetas", lambda a: a[::-1].copy()))),
    ]  # fmt: skip
    return npz_cases(fx, "file-leg", "leg", "value.npy", leg_load, spec)


# --------------------------------------------------------------------------- mission JSON
def mission_load(p: Path) -> Any:
    from auv_gym.planning import Mission

    m = Mission.from_json(p)
    if not np.all(np.isfinite(m.waypoints)):
        raise Wrong("non-finite waypoints loaded")
    return m


def _json_edit(fn: Callable[[dict[str, Any]], Any], keep_digest: bool = False) -> Damage:
    def damage(raw: bytes) -> bytes:
        d = json.loads(raw)
        if not keep_digest:
            d.pop("sha256", None)
        out = fn(d)
        return json.dumps(d if out is None else out).encode()

    return damage


def mission_cases(fx: Fixtures) -> list[Case]:
    area = "file-mission"
    deep = b"[" * 100_000 + b"]" * 100_000
    edits: list[tuple[str, Damage]] = [
        ("empty file", lambda r: b""), ("truncated", lambda r: r[: len(r) // 2]), ("not UTF-8", lambda r: b"\xff\xfe" + r),
        ("null", lambda r: b"null"), ("a list", lambda r: b"[1, 2]"), ("{}", lambda r: b"{}"), ("deeply nested", lambda r: deep),
        ("edited after writing (digest)", _json_edit(lambda d: d["waypoints"][1].__setitem__(0, 0.25), keep_digest=True)),
        ("no waypoints", _json_edit(lambda d: d.pop("waypoints"))),
        ("one waypoint", _json_edit(lambda d: d.__setitem__("waypoints", [[0, 0]]))),
        ("NaN waypoint", _json_edit(lambda d: d.__setitem__("waypoints", [[0, 0], [float("nan"), 0]]))),
        ("Infinity waypoint", _json_edit(lambda d: d.__setitem__("waypoints", [[0, 0], [float("inf"), 0]]))),
        ("waypoint 1e15", _json_edit(lambda d: d.__setitem__("waypoints", [[1e15, 0], [1e15 + 1, 0]]))),
        ("waypoint strings", _json_edit(lambda d: d.__setitem__("waypoints", [["a", "b"], ["c", "d"]]))),
        ("waypoints ragged", _json_edit(lambda d: d.__setitem__("waypoints", [[0, 0], [1]]))),
        ("waypoint bools", _json_edit(lambda d: d.__setitem__("waypoints", [[True, False], [1, 1]]))),
        ("total_reduction a str", _json_edit(lambda d: d.__setitem__("total_reduction", "big"))),
        ("seed -1", _json_edit(lambda d: d.__setitem__("seed", -1))), ("seed 1.5", _json_edit(lambda d: d.__setitem__("seed", 1.5))),
        ("v_r 0", _json_edit(lambda d: d.__setitem__("v_r", 0))), ("d_r 1e999", _json_edit(lambda d: d.__setitem__("d_r", float("inf")))),
        ("history a str", _json_edit(lambda d: d.__setitem__("history", "lots"))),
        ("info a list", _json_edit(lambda d: d.__setitem__("info", [1]))),
    ]  # fmt: skip
    out = [file_case(fx, area, "mission", lb, d, mission_load, suffix=".json") for lb, d in edits]
    out.append(file_case(fx, area, "mission", "digest removed (documented: edited on purpose)",
                         _json_edit(lambda d: None), mission_load, ACCEPT, ".json"))  # fmt: skip
    out.append(file_case(fx, area, "mission", "unknown extra key", _json_edit(lambda d: d.__setitem__("colour", "red")),
                         mission_load, EITHER, ".json"))  # fmt: skip
    missing = fx.root / "missing_mission.json"
    out.append(
        Case(
            area,
            "missing file",
            REFUSE,
            (missing.name,),
            lambda: mission_load(missing),
            errors=(OSError, ValueError),
        )
    )
    out.append(Case(area, "valid file", ACCEPT, (), lambda: mission_load(fx.valid("mission"))))
    return out


# --------------------------------------------------------------------------- NetCDF
def _write_roms(p: Path, drop: tuple[str, ...] = (), values: Any = None) -> Path:
    import xarray as xr

    lon, lat = np.meshgrid(np.linspace(-125.0, -122.0, 7), np.linspace(35.0, 38.0, 5))
    mask = np.ones((5, 7))
    mask[:, -1] = 0.0
    vals = np.where(mask > 0, 1.0 + lon + 2.0 * lat, np.nan) if values is None else values
    ds = xr.Dataset({
        "lon_rho": (("eta_rho", "xi_rho"), lon), "lat_rho": (("eta_rho", "xi_rho"), lat),
        "mask_rho": (("eta_rho", "xi_rho"), mask),
        "err": (("ocean_time", "eta_rho", "xi_rho"), vals[None]),
        "err3d": (("s", "eta_rho", "xi_rho"), np.ones((2, 5, 7))),
    })  # fmt: skip
    ds.drop_vars(list(drop)).to_netcdf(p, engine="scipy", format="NETCDF3_64BIT")
    return p


def netcdf_cases(fx: Fixtures) -> list[Case]:
    try:
        import xarray  # noqa: F401
    except ImportError:
        return []
    from auv_gym.fields import UncertaintyField

    area = "file-netcdf"
    good = _write_roms(fx.root / "valid_roms.nc")
    raw = good.read_bytes()

    def damaged(label: str, data: bytes) -> tuple[Path, Callable[[], Any]]:
        p = fx.path(f"nc {label}", ".nc")
        return p, lambda: (p.write_bytes(data), UncertaintyField.from_netcdf(p, "err"))[1]

    out = []
    rng = np.random.default_rng(3)
    for label, data in [
        ("truncated to half", raw[: len(raw) // 2]), ("first 100 bytes", raw[:100]), ("empty", b""),
        ("garbled header", raw[:4] + rng.bytes(60) + raw[64:]), ("text file", b"netcdf? no\n"),
        ("random bytes", rng.bytes(len(raw))), ("an .npz archive", fx.valid("field").read_bytes()),
    ]:  # fmt: skip
        p, run = damaged(label, data)
        out.append(Case(area, label, REFUSE, (p.name,), run))
    for label, kw, names in [
        ("variable missing", {"variable": "nope"}, ("nope",)), ("mask named but missing", {"variable": "err", "mask": "land_mask"}, ("land_mask",)),
        ("lon missing", {"variable": "err", "lon": "lonx"}, ("lonx",)), ("3-D variable", {"variable": "err3d"}, ("err3d",)),
        ("engine bogus", {"variable": "err", "engine": "bogus"}, ("bogus", "engine")),
    ]:  # fmt: skip
        out.append(
            Case(area, label, REFUSE, names, lambda kw=kw: UncertaintyField.from_netcdf(good, **kw))
        )
    out += _netcdf_files(fx, good)
    return out


def _netcdf_files(fx: Fixtures, good: Path) -> list[Case]:
    """A value problem, the optional mask, a valid and a missing file."""
    from auv_gym.fields import UncertaintyField

    def nc(p: Path, **kw: Any) -> Callable[[], Any]:
        return lambda: UncertaintyField.from_netcdf(p, "err", **kw)

    area = "file-netcdf"
    bad_inf = _write_roms(fx.root / "inf_at_sea.nc", values=np.full((5, 7), np.inf))
    no_mask = _write_roms(fx.root / "no_mask.nc", drop=("mask_rho",), values=np.ones((5, 7)))
    missing = fx.root / "missing.nc"
    return [
        Case(area, "inf at sea nodes", REFUSE, (bad_inf.name,), nc(bad_inf)),
        Case(area, "no mask_rho, default mask (optional)", ACCEPT, (), nc(no_mask)),
        Case(area, "mask=None", ACCEPT, (), nc(no_mask, mask=None)),
        Case(area, "valid file", ACCEPT, (), nc(good)),
        Case(area, "missing file", REFUSE, (missing.name,), nc(missing), errors=NOT_FOUND),
    ]


def loader_cases(fx: Fixtures) -> list[Case]:
    from catalogue.npz_cases import npz_integrity_cases

    return [
        *hjb_cases(fx), *field_cases(fx), *leg_cases(fx), *mission_cases(fx), *netcdf_cases(fx),
        *npz_integrity_cases(fx),
    ]  # fmt: skip
