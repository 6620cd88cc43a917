"""Uncertainty-reduction fields ``R(p)`` (MODEL.md §1).

``R(p)``, ``p = (lon, lat)`` in degrees, is the squared-error reduction of an ocean-model
estimate obtained by observing point ``p``. In Anderson et al. (2012) it comes from ROMS
4D-Var data assimilation and is linearly interpolated between grid nodes; here it is an
:class:`UncertaintyField` on a rectilinear lon/lat grid with a boolean land mask, with

- bilinear interpolation ``field(points)`` for points of shape ``(..., 2)`` as (lon, lat),
  and ``fill_value`` (default 0: nothing is learnt where there is no model) outside the grid;
- :meth:`UncertaintyField.default` -- the synthetic California Current field shipped in
  ``auv_gym/data/default_field.npz`` (made by ``scripts/make_default_field.py``; see that
  script and :data:`DEFAULT_FIELD_FILE` for how);
- loaders for real data: :meth:`UncertaintyField.from_netcdf` (ROMS-style: ``lon_rho``,
  ``lat_rho``, ``mask_rho``; through xarray) and :meth:`UncertaintyField.from_npz`.

Loaders read ``R = 0`` on land nodes: :meth:`~UncertaintyField.from_netcdf` on every land
node (ROMS stores fill values there), :meth:`~UncertaintyField.from_npz` where a land node
holds a non-finite value (finite ones are kept, so ``to_npz``/``from_npz`` round-trips). A
non-finite value at a sea node, a missing variable, mismatched shapes or an unreadable file
raise ``ValueError`` naming the file. NaN query points raise ``ValueError`` naming
``points`` in every query (``__call__``, ``land_at``, the scalar and vector functions).
"""

from __future__ import annotations

import bisect
import json
import math
import os
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.io import ArchiveError, NpzArchive, write_atomic

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: File name, inside ``auv_gym/data``, of the shipped default field.
DEFAULT_FIELD_FILE = "default_field.npz"

# Relative tolerance under which a coordinate axis counts as uniformly spaced (then the
# scalar interpolator finds the cell by arithmetic instead of bisection).
_UNIFORM_RTOL = 1e-9


def _as_axis(name: str, axis: ArrayLike) -> FloatArray:
    arr = np.asarray(axis, dtype=np.float64)
    if arr.ndim != 1 or arr.size < 2:
        raise ValueError(
            f"{name} must be a 1-D array of at least 2 coordinates; got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite coordinates")
    if not np.all(np.diff(arr) > 0):
        raise ValueError(f"{name} must be strictly increasing")
    return arr


class UncertaintyField:
    """``R(p)`` on a rectilinear lon/lat grid, bilinearly interpolated.

    Parameters
    ----------
    lon:
        ``(nx,)`` strictly increasing longitudes, degrees.
    lat:
        ``(ny,)`` strictly increasing latitudes, degrees.
    values:
        ``(ny, nx)`` finite values of ``R`` at the nodes (``values[j, i]`` at
        ``(lon[i], lat[j])``), in the units of the data (the default field is normalised so
        that its concentrated region peaks near 1).
    land:
        ``(ny, nx)`` boolean mask, ``True`` on land nodes; ``None`` means all sea.
    name:
        A label stored in missions planned on this field.
    fill_value:
        ``R`` outside the grid (default 0).
    metadata:
        Free-form JSON-serialisable provenance (e.g. how a synthetic field was made).
    """

    def __init__(
        self,
        lon: ArrayLike,
        lat: ArrayLike,
        values: ArrayLike,
        land: ArrayLike | None = None,
        *,
        name: str = "custom",
        fill_value: float = 0.0,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        self.lon = _as_axis("lon", lon)
        self.lat = _as_axis("lat", lat)
        shape = (self.lat.size, self.lon.size)
        vals = np.asarray(values, dtype=np.float64)
        if vals.shape != shape:
            raise ValueError(f"values must have shape (ny, nx) = {shape}; got {vals.shape}")
        if not np.all(np.isfinite(vals)):
            raise ValueError("values must be finite everywhere (set land nodes to 0)")
        if land is None:
            mask = np.zeros(shape, dtype=bool)
        else:
            mask = np.asarray(land)
            if mask.shape != shape:
                raise ValueError(f"land must have shape (ny, nx) = {shape}; got {mask.shape}")
            mask = mask.astype(bool)
        if not math.isfinite(fill_value):
            raise ValueError(f"fill_value must be finite; got {fill_value!r}")
        self.values: FloatArray = vals
        self.land: BoolArray = mask
        self.name = str(name)
        self.fill_value = float(fill_value)
        self.metadata: dict[str, Any] = dict(metadata or {})
        for arr in (self.lon, self.lat, self.values, self.land):
            arr.setflags(write=False)

    # ----------------------------------------------------------------------------- queries
    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return (self.lat.size, self.lon.size)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(lon_min, lon_max, lat_min, lat_max)`` of the grid."""
        return (float(self.lon[0]), float(self.lon[-1]), float(self.lat[0]), float(self.lat[-1]))

    @property
    def peak(self) -> FloatArray:
        """``(2,)`` (lon, lat) of the largest node value."""
        j, i = np.unravel_index(int(np.argmax(self.values)), self.shape)
        return np.array([self.lon[i], self.lat[j]])

    def _cells(
        self, points: ArrayLike
    ) -> tuple[FloatArray, NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray, BoolArray]:
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[-1:] != (2,):
            raise ValueError(f"points must have shape (..., 2) as (lon, lat); got {pts.shape}")
        if np.isnan(pts).any():
            raise ValueError("points must not contain NaN coordinates")
        x, y = pts[..., 0], pts[..., 1]
        inside = (x >= self.lon[0]) & (x <= self.lon[-1]) & (y >= self.lat[0]) & (y <= self.lat[-1])
        i = np.clip(np.searchsorted(self.lon, x, side="right") - 1, 0, self.lon.size - 2)
        j = np.clip(np.searchsorted(self.lat, y, side="right") - 1, 0, self.lat.size - 2)
        tx = np.clip((x - self.lon[i]) / (self.lon[i + 1] - self.lon[i]), 0.0, 1.0)
        ty = np.clip((y - self.lat[j]) / (self.lat[j + 1] - self.lat[j]), 0.0, 1.0)
        return pts, i, j, tx, ty, inside

    def __call__(self, points: ArrayLike) -> FloatArray:
        """Bilinear ``R`` at ``points`` of shape ``(..., 2)``; returns shape ``(...)``.

        On the cell ``[lon_i, lon_{i+1}] x [lat_j, lat_{j+1}]`` with fractions ``tx, ty``:
        ``R = (1-tx)(1-ty) v_ji + tx(1-ty) v_j,i+1 + (1-tx) ty v_j+1,i + tx ty v_j+1,i+1``.
        NaN coordinates raise ``ValueError``; points outside the grid get ``fill_value``.
        """
        pts, i, j, tx, ty, inside = self._cells(points)
        v = self.values
        out = (1.0 - ty) * ((1.0 - tx) * v[j, i] + tx * v[j, i + 1]) + ty * (
            (1.0 - tx) * v[j + 1, i] + tx * v[j + 1, i + 1]
        )
        return np.where(inside, out, self.fill_value)

    def land_at(self, points: ArrayLike) -> BoolArray:
        """Land mask at the grid node nearest each point; ``(..., 2) -> (...)``.

        Points outside the grid are not land (there is no coastline data there); NaN
        coordinates raise ``ValueError``.
        """
        pts, i, j, tx, ty, inside = self._cells(points)
        ii = i + (tx >= 0.5)
        jj = j + (ty >= 0.5)
        return np.asarray(inside & self.land[jj, ii], dtype=bool)

    def contains(self, points: ArrayLike) -> BoolArray:
        """Whether points of shape ``(..., 2)`` lie inside the grid's lon/lat box (NaN
        coordinates raise ``ValueError``)."""
        return self._cells(points)[5]

    def scalar_function(self) -> Callable[[float, float], float]:
        """A pure-Python ``R(lon, lat) -> float`` equal to :meth:`__call__` for one point.

        For the annealing inner loop, where a NumPy call per point would cost more than the
        arithmetic: the grid is held as a flat list and the cell found by arithmetic on a
        uniform axis, by bisection otherwise. NaN coordinates raise ``ValueError`` (tested
        only on the outside-the-grid branch, which NaN always takes: no cost inside).
        """
        lon, lat = self.lon.tolist(), self.lat.tolist()
        nx, ny = len(lon), len(lat)
        flat = self.values.ravel().tolist()
        x0, x1, y0, y1 = lon[0], lon[-1], lat[0], lat[-1]
        dx = (x1 - x0) / (nx - 1)
        dy = (y1 - y0) / (ny - 1)
        ux = bool(np.allclose(np.diff(self.lon), dx, rtol=_UNIFORM_RTOL, atol=0.0))
        uy = bool(np.allclose(np.diff(self.lat), dy, rtol=_UNIFORM_RTOL, atol=0.0))
        fill = self.fill_value
        bl = bisect.bisect_right

        def value(x: float, y: float) -> float:
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                if x != x or y != y:
                    raise ValueError("points must not contain NaN coordinates")
                return fill
            if ux:
                i = min(int((x - x0) / dx), nx - 2)
            else:
                i = min(bl(lon, x) - 1, nx - 2)
            if uy:
                j = min(int((y - y0) / dy), ny - 2)
            else:
                j = min(bl(lat, y) - 1, ny - 2)
            tx = (x - lon[i]) / (lon[i + 1] - lon[i])
            ty = (y - lat[j]) / (lat[j + 1] - lat[j])
            tx = 0.0 if tx < 0.0 else (1.0 if tx > 1.0 else tx)
            ty = 0.0 if ty < 0.0 else (1.0 if ty > 1.0 else ty)
            k = j * nx + i
            return (1.0 - ty) * ((1.0 - tx) * flat[k] + tx * flat[k + 1]) + ty * (
                (1.0 - tx) * flat[k + nx] + tx * flat[k + nx + 1]
            )

        return value

    def vector_function(
        self, *, assume_inside: bool = False
    ) -> Callable[[FloatArray, FloatArray], FloatArray]:
        """``R(lon, lat)`` for 1-D arrays ``(B,)``, equal to :meth:`__call__`, with less overhead.

        On uniform axes the cell is found by arithmetic (no ``searchsorted``), and the grid
        is flattened once; used for batches of candidate moves in the annealing loop.
        ``assume_inside=True`` skips the outside-the-grid test (the caller guarantees it,
        so NaN is excluded too); otherwise NaN coordinates raise ``ValueError``.
        """
        nx, ny = self.lon.size, self.lat.size
        x0, x1, y0, y1 = self.bounds
        dx = (x1 - x0) / (nx - 1)
        dy = (y1 - y0) / (ny - 1)
        uniform = bool(
            np.allclose(np.diff(self.lon), dx, rtol=_UNIFORM_RTOL, atol=0.0)
            and np.allclose(np.diff(self.lat), dy, rtol=_UNIFORM_RTOL, atol=0.0)
        )
        if not uniform:
            return lambda x, y: self(np.stack([x, y], axis=-1))
        flat = self.values.ravel()
        lon, lat, fill = self.lon, self.lat, self.fill_value

        def value(x: FloatArray, y: FloatArray) -> FloatArray:
            if not assume_inside:
                inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
                if not inside.all() and (np.isnan(x).any() or np.isnan(y).any()):
                    raise ValueError("points must not contain NaN coordinates")
            i = np.minimum(((x - x0) / dx).astype(np.intp), nx - 2)
            j = np.minimum(((y - y0) / dy).astype(np.intp), ny - 2)
            np.maximum(i, 0, out=i)
            np.maximum(j, 0, out=j)
            tx = (x - lon[i]) / (lon[i + 1] - lon[i])
            ty = (y - lat[j]) / (lat[j + 1] - lat[j])
            if not assume_inside:
                np.clip(tx, 0.0, 1.0, out=tx)
                np.clip(ty, 0.0, 1.0, out=ty)
            k = j * nx + i
            out = (1.0 - ty) * ((1.0 - tx) * flat[k] + tx * flat[k + 1]) + ty * (
                (1.0 - tx) * flat[k + nx] + tx * flat[k + nx + 1]
            )
            return out if assume_inside else np.where(inside, out, fill)

        return value

    def scalar_land_function(self) -> Callable[[float, float], bool]:
        """A pure-Python ``land(lon, lat) -> bool`` equal to :meth:`land_at` for one point
        (NaN coordinates raise ``ValueError``)."""
        lon, lat = self.lon.tolist(), self.lat.tolist()
        nx, ny = len(lon), len(lat)
        flat = self.land.ravel().tolist()
        x0, x1, y0, y1 = lon[0], lon[-1], lat[0], lat[-1]
        bl = bisect.bisect_right

        def land(x: float, y: float) -> bool:
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                if x != x or y != y:
                    raise ValueError("points must not contain NaN coordinates")
                return False
            i = min(bl(lon, x) - 1, nx - 2)
            j = min(bl(lat, y) - 1, ny - 2)
            if (x - lon[i]) / (lon[i + 1] - lon[i]) >= 0.5:
                i += 1
            if (y - lat[j]) / (lat[j + 1] - lat[j]) >= 0.5:
                j += 1
            return bool(flat[j * nx + i])

        return land

    def __repr__(self) -> str:
        lo0, lo1, la0, la1 = self.bounds
        return (
            f"UncertaintyField(name={self.name!r}, shape={self.shape}, "
            f"lon=[{lo0:g}, {lo1:g}], lat=[{la0:g}, {la1:g}], max={self.values.max():.4g})"
        )

    # ------------------------------------------------------------------------ constructors
    @classmethod
    def default(cls) -> UncertaintyField:
        """The shipped synthetic California Current field (see ``make_default_field.py``).

        126°W–121°W, 34°N–40°N on a 0.025° grid: a flat background with weak smooth
        structure, one concentrated region of high reduction offshore near 37°N, plus the
        paper's "small Gaussian of covariance 50" (50 deg² isotropic) at the peak; land from
        the ``global-land-mask`` coastline, ``R = 0`` on land. It is synthetic: it stands in
        for the ROMS 4D-Var field of the paper, which is not public.
        """
        ref = resources.files("auv_gym") / "data" / DEFAULT_FIELD_FILE
        with resources.as_file(ref) as path:
            return cls.from_npz(path)

    @classmethod
    def from_npz(cls, path: str | os.PathLike[str]) -> UncertaintyField:
        """Load a field written by :meth:`to_npz` (arrays ``lon``, ``lat``, ``values``,
        optional ``land`` and a JSON object string ``meta``).

        Non-finite ``values`` on land nodes are read as 0 (finite ones are kept, so that
        ``to_npz``/``from_npz`` round-trips exactly). Every problem -- not an ``.npz``
        archive, a damaged one, a missing array, ``meta`` not a JSON object, mismatched
        shapes, a non-finite value at a sea node -- raises one ``ValueError`` naming the file.
        """
        p = Path(path)
        try:
            with open(p, "rb") as fh:
                magic = fh.read(4)
        except OSError as exc:
            if isinstance(exc, FileNotFoundError):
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
            return cls(
                arrays["lon"],
                arrays["lat"],
                vals,
                land,
                name=name,
                fill_value=fill,
                metadata=meta,
            )
        except (ValueError, TypeError, OverflowError) as exc:
            raise ValueError(f"{p}: {exc}") from exc

    def to_npz(self, path: str | os.PathLike[str], *, dtype: type = np.float64) -> None:
        """Write the field atomically as a compressed ``.npz`` (``dtype`` for ``values``)."""
        meta = dict(self.metadata, name=self.name, fill_value=self.fill_value)

        def write(fh: Any) -> None:
            np.savez_compressed(
                fh,
                lon=self.lon,
                lat=self.lat,
                values=self.values.astype(dtype),
                land=self.land,
                meta=np.array(json.dumps(meta)),
            )

        write_atomic(path, write)

    @classmethod
    def from_netcdf(
        cls,
        path: str | os.PathLike[str],
        variable: str,
        *,
        lon: str = "lon_rho",
        lat: str = "lat_rho",
        mask: str | None = "auto",
        engine: str | None = None,
        name: str | None = None,
        atol: float = 1e-6,
    ) -> UncertaintyField:
        """Load ``variable`` from a ROMS-style NetCDF file through xarray.

        ``lon``/``lat`` may be 2-D ``(eta, xi)`` arrays (ROMS ``lon_rho``, ``lat_rho``) of a
        rectilinear grid -- every row of ``lon`` equal and every column of ``lat`` equal to
        within ``atol`` -- or 1-D axes. ``variable`` must be ``(eta, xi)`` after dropping
        length-1 dimensions (e.g. ``ocean_time``). A latitude axis stored north-to-south is
        flipped.

        ``mask`` is optional: the land mask (ROMS convention: 1 sea, 0 land), and land
        nodes get ``R = 0`` whatever the file holds there. ``"auto"`` (default) uses
        ``mask_rho`` if the file has it and otherwise treats every node as sea; a variable
        name requires that variable; ``None`` ignores any mask.

        Requires ``xarray`` (the ``netcdf`` extra) and a NetCDF backend (``scipy`` reads
        NetCDF3; ``netCDF4`` or ``h5netcdf`` read NetCDF4), selected by ``engine``. A
        missing variable, mismatched shapes, a non-finite value at a sea node or a file
        the backend cannot read (truncated, garbled) raise ``ValueError`` naming the file;
        a missing file raises ``FileNotFoundError``.
        """
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"no NetCDF file at {p}")
        vals, lon2, lat2, msk = _read_netcdf(p, variable, lon, lat, mask, engine)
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
        try:
            return cls(lon1, lat1, vals, land, name=name or f"{p.stem}:{variable}")
        except ValueError as exc:
            raise ValueError(f"{p}: {exc}") from None

    @classmethod
    def from_gaussians(
        cls,
        lon: ArrayLike,
        lat: ArrayLike,
        centers: ArrayLike,
        heights: ArrayLike,
        sigmas: ArrayLike,
        *,
        background: float = 0.0,
        land: ArrayLike | None = None,
        name: str = "gaussians",
    ) -> UncertaintyField:
        """A sum of isotropic Gaussian bumps on the grid ``lon x lat``.

        ``R(p) = background + sum_k h_k exp(-|p - c_k|^2 / (2 s_k^2))`` with ``centers``
        ``(K, 2)``, ``heights`` ``(K,)`` and ``sigmas`` ``(K,)`` (degrees). Used for test and
        benchmark fields with known, separated peaks.
        """
        c = np.atleast_2d(np.asarray(centers, dtype=np.float64))
        h = np.atleast_1d(np.asarray(heights, dtype=np.float64))
        s = np.atleast_1d(np.asarray(sigmas, dtype=np.float64))
        if c.shape[-1] != 2 or h.shape != (c.shape[0],) or s.shape != (c.shape[0],):
            raise ValueError(
                f"centers (K, 2), heights (K,), sigmas (K,) must agree; got {c.shape}, {h.shape}, {s.shape}"
            )
        if np.any(s <= 0):
            raise ValueError("sigmas must be > 0")
        x, y = np.meshgrid(_as_axis("lon", lon), _as_axis("lat", lat))
        d2 = (x[..., None] - c[:, 0]) ** 2 + (y[..., None] - c[:, 1]) ** 2
        vals = background + np.sum(h * np.exp(-d2 / (2.0 * s**2)), axis=-1)
        meta = {"centers": c.tolist(), "heights": h.tolist(), "sigmas": s.tolist()}
        return cls(lon, lat, vals, land, name=name, metadata=meta)


#: Provenance defaults of the shipped synthetic field (``scripts/make_default_field.py``).
CALIFORNIA_BOX = (-126.0, -121.0, 34.0, 40.0)
CALIFORNIA_RESOLUTION = 0.025
CALIFORNIA_SEED = 2012
#: Height of the paper's added "small Gaussian of covariance 50", relative to the peak of
#: the concentrated region (the paper does not give it; MODEL.md §1 makes it a parameter).
CALIFORNIA_TILT_HEIGHT = 0.05
#: Covariance of that Gaussian, deg² (paper: 50, read literally as 50·I).
CALIFORNIA_TILT_COVARIANCE = 50.0
#: Latitudes of the coastal start and end points (Fig. 3: both on the coast).
CALIFORNIA_ENDPOINT_LATS = (36.5, 38.0)


def _coast_node(lon: FloatArray, lat: FloatArray, land: BoolArray, at_lat: float) -> list[float]:
    """Westernmost land node of the row nearest ``at_lat`` whose east neighbour is land too
    (so a one-node island or rock is not taken for the coast)."""
    j = int(np.argmin(np.abs(lat - at_lat)))
    row = land[j]
    both = row[:-1] & row[1:]
    if not both.any():
        raise ValueError(f"no coastline in the grid row at latitude {lat[j]:.3f}")
    i = int(np.argmax(both))
    return [float(lon[i]), float(lat[j])]


def make_california_field(
    *,
    resolution: float = CALIFORNIA_RESOLUTION,
    seed: int = CALIFORNIA_SEED,
    tilt_height: float = CALIFORNIA_TILT_HEIGHT,
    tilt_covariance: float = CALIFORNIA_TILT_COVARIANCE,
    is_land: Callable[[FloatArray, FloatArray], BoolArray] | None = None,
) -> UncertaintyField:
    """Build the synthetic stand-in for the paper's ROMS field (what ``default()`` loads).

    On :data:`CALIFORNIA_BOX` (126°W–121°W, 34°N–40°N) at ``resolution`` degrees:

    ``R = B(p) + C(p) + T(p)`` at sea nodes, ``R = 0`` on land, where

    - ``B`` -- flat background 0.02 plus a weak smooth random relief of amplitude 0.03
      (white noise from ``np.random.default_rng(seed)`` smoothed by a Gaussian filter of
      0.5° standard deviation, rescaled to [0, 1]);
    - ``C`` -- the concentrated region offshore near 37°N: an anisotropic Gaussian of
      height 1 at (123.4°W, 37.0°N), standard deviations 0.45° (lon) and 0.25° (lat), and a
      weaker lobe of height 0.5 at (124.0°W, 36.6°N), standard deviation 0.2°;
    - ``T`` -- the paper's added Gaussian of covariance ``tilt_covariance``·I (50 deg²)
      centred on the peak of ``B + C``, of height ``tilt_height`` (0.05).

    Land is ``is_land(lat, lon)`` at the nodes, by default ``global_land_mask.globe.is_land``
    (the ``data`` extra). The metadata hold the recipe and the coastal start/end points at
    latitudes :data:`CALIFORNIA_ENDPOINT_LATS` (westernmost land node of those rows).
    """
    from scipy.ndimage import gaussian_filter

    if is_land is None:
        try:
            from global_land_mask import globe
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError(
                "make_california_field needs global-land-mask: pip install 'auv_gym[data]'"
            ) from exc
        is_land = globe.is_land
    lon0, lon1, lat0, lat1 = CALIFORNIA_BOX
    lon = np.round(np.arange(lon0, lon1 + resolution / 2, resolution), 6)
    lat = np.round(np.arange(lat0, lat1 + resolution / 2, resolution), 6)
    x, y = np.meshgrid(lon, lat)
    rng = np.random.default_rng(seed)
    relief = gaussian_filter(rng.standard_normal(x.shape), sigma=0.5 / resolution, mode="reflect")
    relief = (relief - relief.min()) / (relief.max() - relief.min())
    background = 0.02 + 0.03 * relief
    core = np.exp(-0.5 * (((x + 123.4) / 0.45) ** 2 + ((y - 37.0) / 0.25) ** 2))
    lobe = 0.5 * np.exp(-0.5 * ((x + 124.0) ** 2 + (y - 36.6) ** 2) / 0.2**2)
    base = background + core + lobe
    land = np.asarray(is_land(y, x), dtype=bool)
    sea_base = np.where(land, -np.inf, base)
    jp, ip = np.unravel_index(int(np.argmax(sea_base)), base.shape)
    peak = (float(lon[ip]), float(lat[jp]))
    tilt = tilt_height * np.exp(-0.5 * ((x - peak[0]) ** 2 + (y - peak[1]) ** 2) / tilt_covariance)
    values = np.where(land, 0.0, base + tilt)
    meta = {
        "synthetic": True,
        "recipe": "auv_gym.fields.make_california_field",
        "resolution": resolution,
        "seed": seed,
        "tilt_height": tilt_height,
        "tilt_covariance": tilt_covariance,
        "tilt_center": list(peak),
        "land_source": "global-land-mask (GLOBE 1 km)"
        if is_land.__module__.startswith("global_land_mask")
        else is_land.__module__,
        "start": _coast_node(lon, lat, land, CALIFORNIA_ENDPOINT_LATS[0]),
        "end": _coast_node(lon, lat, land, CALIFORNIA_ENDPOINT_LATS[1]),
    }
    return UncertaintyField(lon, lat, values, land, name="california-synthetic", metadata=meta)


def random_peaks_field(
    rng: np.random.Generator,
    *,
    n_peaks: int = 4,
    box: tuple[float, float, float, float] = (0.0, 8.0, 0.0, 8.0),
    min_separation: float = 2.5,
    sigma: float = 0.4,
    heights: tuple[float, float] = (0.5, 1.0),
    resolution: float = 0.04,
    margin: float = 1.0,
) -> UncertaintyField:
    """A multi-peak benchmark field: ``n_peaks`` Gaussian bumps a few degrees apart.

    Centres uniform in ``box`` shrunk by ``margin``, redrawn until every pair is at least
    ``min_separation`` apart; heights uniform in ``heights``; common standard deviation
    ``sigma`` (degrees); no land. With the paper's ``D_R = 0.3`` a bump holds a handful of
    useful points, so a 15-point path has to choose which peaks to visit.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator")
    lo0, lo1, la0, la1 = box
    for _ in range(10_000):
        c = rng.uniform(
            [lo0 + margin, la0 + margin], [lo1 - margin, la1 - margin], size=(n_peaks, 2)
        )
        d = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
        if n_peaks < 2 or d[np.triu_indices(n_peaks, 1)].min() >= min_separation:
            break
    else:
        raise ValueError(f"cannot place {n_peaks} peaks {min_separation} apart in {box}")
    h = rng.uniform(*heights, size=n_peaks)
    lon = np.round(np.arange(lo0, lo1 + resolution / 2, resolution), 9)
    lat = np.round(np.arange(la0, la1 + resolution / 2, resolution), 9)
    return UncertaintyField.from_gaussians(
        lon, lat, c, h, np.full(n_peaks, sigma), name="random-peaks"
    )


#: ``from_netcdf``'s default ``mask``: ROMS ``mask_rho`` if present, else no land mask.
_AUTO_MASK = "auto"
_ROMS_MASK = "mask_rho"


def _read_netcdf(
    p: Path, variable: str, lon: str, lat: str, mask: str | None, engine: str | None
) -> tuple[FloatArray, FloatArray, FloatArray, np.ndarray | None]:
    """``(values squeezed, lon, lat, mask or None)`` as read by xarray from ``p``.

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
    return vals, lon2, lat2, msk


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
    return arrays, meta
