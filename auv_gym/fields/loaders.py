"""Reading and writing field files: ``.npz`` (as :meth:`UncertaintyField.to_npz` writes)
and ROMS-style NetCDF (through xarray).

The readers return plain arrays (and, for ``.npz``, the keyword arguments of
:class:`~auv_gym.fields.UncertaintyField`); the class validates them. Every problem with a
file -- damage of any kind, a missing array or variable, mismatched shapes, a non-finite
value at a sea node -- is one ``ValueError`` naming the file; a missing file is
``FileNotFoundError``. ``.npz`` members are read through :class:`auv_gym.npz_archive.NpzArchive`,
which checks each header (shape, dtype, sizes) before reading the data.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auv_gym.files import open_regular
from auv_gym.io import write_atomic
from auv_gym.npz_archive import ArchiveError, NpzArchive, npz_member_checksum

FloatArray = NDArray[np.float64]


def read_field_npz(p: Path) -> dict[str, Any]:
    """The keyword arguments of ``UncertaintyField(**kwargs)`` stored in the ``.npz`` file ``p``.

    Non-finite ``values`` on land nodes are read as 0 (finite ones are kept).
    """
    try:
        with open_regular(p) as fh:
            magic = fh.read(4)
    except OSError as exc:
        if isinstance(exc, (FileNotFoundError, IsADirectoryError)):
            raise
        raise ValueError(f"{p}: cannot read the field file: {exc}") from exc
    if magic[:2] != b"PK":
        raise ValueError(
            f"{p} is not an .npz archive (a zip file as written by UncertaintyField.to_npz)"
        )
    try:
        with NpzArchive(p) as archive:
            arrays, meta = _read_field_archive(archive)
    except ArchiveError as exc:
        raise ValueError(f"{p} is a damaged or unreadable .npz archive: {exc}") from exc
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None
    try:
        vals = arrays["values"].astype(np.float64)
        land = arrays.get("land")
        if land is not None:
            # Land nodes may hold fill values (NaN) in the file: R = 0 there.
            vals = np.where(land.astype(bool) & ~np.isfinite(vals), 0.0, vals)
        if not np.all(np.isfinite(vals)):
            bad = int(np.count_nonzero(~np.isfinite(vals)))
            raise ValueError(f"values are non-finite at {bad} sea node(s)")
        name = str(meta.pop("name", p.stem))
        fill = float(meta.pop("fill_value", 0.0))
    except (ValueError, TypeError, OverflowError) as exc:
        raise ValueError(f"{p}: {exc}") from exc
    return {
        "lon": arrays["lon"],
        "lat": arrays["lat"],
        "values": vals,
        "land": land,
        "name": name,
        "fill_value": fill,
        "metadata": meta,
    }


def write_field_npz(
    path: str | os.PathLike[str],
    lon: np.ndarray,
    lat: np.ndarray,
    values: np.ndarray,
    land: np.ndarray,
    meta: dict[str, Any],
) -> None:
    """Write the arrays and the JSON object ``meta`` atomically as a compressed ``.npz``,
    with a ``checksum`` member over each member's dtype, shape and bytes
    (:func:`auv_gym.npz_archive.npz_member_checksum`; checked on reading when present)."""
    data = {"lon": lon, "lat": lat, "values": values, "land": land,
            "meta": np.array(json.dumps(meta))}  # fmt: skip
    data = {k: np.asarray(v) for k, v in data.items()}
    data["checksum"] = np.array(npz_member_checksum(data, _CHECKED))

    def write(fh: Any) -> None:
        np.savez_compressed(fh, **data)  # type: ignore[arg-type]

    write_atomic(path, write)


def read_field_netcdf(
    p: Path,
    variable: str,
    lon: str,
    lat: str,
    mask: str | None,
    engine: str | None,
    atol: float,
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_] | None]:
    """``(lon, lat, values, land or None)`` of a ROMS-style NetCDF file, latitude ascending
    and ``R = 0`` on land (see :meth:`UncertaintyField.from_netcdf` for the arguments)."""
    if not p.is_file():
        raise FileNotFoundError(f"no NetCDF file at {p}")
    vals, lon2, lat2, mask, msk = _read_netcdf(p, variable, lon, lat, mask, engine)
    if vals.ndim != 2:
        raise ValueError(f"{p}: {variable} must be 2-D (eta, xi); got shape {vals.shape}")
    shape = vals.shape
    lon1, lat1 = _rectilinear_axes(p, variable, shape, (lon, lon2), (lat, lat2), atol)
    land = None
    if msk is not None:
        if msk.shape != shape:
            raise ValueError(f"{p}: {mask} shape {msk.shape} must match {variable} {shape}")
        land = ~(np.nan_to_num(msk.astype(np.float64), nan=0.0) > 0.5)
        vals = np.where(land, 0.0, vals)
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"{p}: {variable} has non-finite values at sea nodes")
    if lat1.size > 1 and lat1[0] > lat1[-1]:
        lat1, vals = lat1[::-1], vals[::-1]
        land = None if land is None else land[::-1]
    return lon1, lat1, vals, land


#: ``from_netcdf``'s default ``mask``: ROMS ``mask_rho`` if present, else no land mask.
_AUTO_MASK = "auto"
_ROMS_MASK = "mask_rho"


def _read_netcdf(
    p: Path, variable: str, lon: str, lat: str, mask: str | None, engine: str | None
) -> tuple[FloatArray, FloatArray, FloatArray, str | None, np.ndarray | None]:
    """``(values squeezed, lon, lat, mask name, mask or None)`` as read by xarray from ``p``
    (``mask="auto"`` resolved to ``"mask_rho"`` or ``None``).

    A missing variable (or an explicitly named missing mask) is a ``ValueError`` naming
    the file; so is anything the backend raises on a truncated or garbled file.
    """
    try:
        import xarray as xr
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "UncertaintyField.from_netcdf needs xarray: pip install 'auv_gym[netcdf]'"
        ) from exc
    try:
        ds = xr.open_dataset(p, engine=engine)
    except Exception as exc:  # any backend's error on a damaged file
        raise ValueError(f"{p}: cannot read the NetCDF file: {type(exc).__name__}: {exc}") from exc
    with ds:
        found = set(map(str, ds.variables))
        if mask == _AUTO_MASK:
            mask = _ROMS_MASK if _ROMS_MASK in found else None
        names = [variable, lon, lat] + ([mask] if mask is not None else [])
        missing = [n for n in names if n not in found]
        if missing:
            raise ValueError(f"{p}: missing variable(s) {missing}; found {sorted(found)}")
        try:
            vals = np.asarray(ds[variable].squeeze().values, dtype=np.float64)
            lon2 = np.asarray(ds[lon].values, dtype=np.float64)
            lat2 = np.asarray(ds[lat].values, dtype=np.float64)
            msk = None if mask is None else np.asarray(ds[mask].squeeze().values)
        except Exception as exc:  # truncated data, undecodable values, ...
            raise ValueError(
                f"{p}: cannot read the NetCDF data: {type(exc).__name__}: {exc}"
            ) from exc
    return vals, lon2, lat2, mask, msk


def _rectilinear_axes(
    p: Path,
    variable: str,
    shape: tuple[int, ...],
    lon: tuple[str, FloatArray],
    lat: tuple[str, FloatArray],
    atol: float,
) -> tuple[FloatArray, FloatArray]:
    """1-D ``(lon, lat)`` axes from 1-D axes or 2-D rectilinear ``(eta, xi)`` arrays."""
    (lon_name, lon2), (lat_name, lat2) = lon, lat
    if lon2.ndim == 2 and lat2.ndim == 2:
        if lon2.shape != shape or lat2.shape != shape:
            raise ValueError(
                f"{p}: {lon_name} {lon2.shape} and {lat_name} {lat2.shape} must match "
                f"{variable} {shape}"
            )
        if not (
            np.allclose(lon2, lon2[:1, :], atol=atol) and np.allclose(lat2, lat2[:, :1], atol=atol)
        ):
            raise ValueError(
                f"{p}: {lon_name}/{lat_name} describe a curvilinear grid; only rectilinear "
                f"grids (lon constant along eta, lat constant along xi) are supported"
            )
        return lon2[0, :], lat2[:, 0]
    if lon2.ndim == 1 and lat2.ndim == 1:
        if (lat2.size, lon2.size) != shape:
            raise ValueError(
                f"{p}: {variable} shape {shape} must be ({lat_name}.size, {lon_name}.size) = "
                f"{(lat2.size, lon2.size)}"
            )
        return lon2, lat2
    raise ValueError(f"{p}: {lon_name} and {lat_name} must both be 1-D or both 2-D")


#: Members covered by the checksum of a field file, in this order.
_CHECKED = ("lon", "lat", "values", "land", "meta")

#: Longest coordinate axis read from a field file.
_MAX_AXIS = 10_000_000


def _read_field_archive(archive: NpzArchive) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays and the ``meta`` object of a field archive, each header checked first.

    ``lon``/``lat`` must be 1-D numbers; ``values`` and ``land`` must have the shape
    ``(lat.size, lon.size)`` (checked on the header, before the data are read). Raises
    ``ValueError`` (without the file name) for content problems, ``ArchiveError`` for
    damage.
    """
    missing = [k for k in ("lon", "lat", "values") if k not in archive.names]
    if missing:
        raise ValueError(f"missing array(s) {missing}; found {sorted(archive.names)}")
    arrays = {k: archive.read(k, ndim=1, kinds="fiu", max_size=_MAX_AXIS) for k in ("lon", "lat")}
    shape = (arrays["lat"].size, arrays["lon"].size)
    for key, kinds in (("values", "fiu"), ("land", "biuf")):
        if key not in archive.names:
            continue
        head = archive.header(key)
        if head.dtype.kind not in kinds:
            raise ValueError(f"{key} must be numeric; got dtype {head.dtype}")
        if head.shape != shape and key == "values":
            raise ValueError(f"values must have shape (ny, nx) = {shape}; got {head.shape}")
        if head.shape != shape:
            raise ValueError(f"land has shape {head.shape} but values {shape}")
        arrays[key] = archive.read(key, shape=shape, kinds=kinds)
    meta: dict[str, Any] = {}
    if "meta" in archive.names:
        head = archive.header("meta")
        if head.shape != () or head.dtype.kind != "U":
            raise ValueError(f"meta must be a JSON string; got {head.dtype} {head.shape}")
        try:
            parsed = json.loads(archive.read_text("meta"))
        except (json.JSONDecodeError, RecursionError) as exc:
            raise ValueError(f"meta is not valid JSON: {exc}") from exc
        if not isinstance(parsed, dict):
            raise ValueError(f"meta must be a JSON object; got {type(parsed).__name__}")
        meta = parsed
    if "checksum" in archive.names:  # written by write_field_npz (files of others have none)
        data = dict(arrays)
        if "meta" in archive.names:
            data["meta"] = np.array(archive.read_text("meta"))
        names = [k for k in _CHECKED if k in archive.names]
        if archive.read_text("checksum", max_chars=64) != npz_member_checksum(
            data, names, archive.headers
        ):
            raise ValueError("its checksum does not match its contents")
    return arrays, meta
