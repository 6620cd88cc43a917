"""The :class:`UncertaintyField` class: ``R(p)`` on a rectilinear lon/lat grid.

Every query -- the vectorised ones and the pure-Python scalar functions alike -- locates a
point by the one rule of :mod:`auv_gym.fields.grid` (inside test, NaN, cell, clipping) and
then interpolates ``R`` bilinearly in the cell (``fill_value`` outside) or reads the land
mask at the nearest node (``False`` outside).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_gym.fields.grid import as_axis, inside_box, scalar_lookup, vector_lookup
from auv_gym.fields.loaders import read_field_netcdf, read_field_npz, write_field_npz
from auv_gym.validation import check_memory

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: File name, inside ``auv_gym/data``, of the shipped default field.
DEFAULT_FIELD_FILE = "default_field.npz"
#: Largest working memory of :meth:`UncertaintyField.from_gaussians` (and so of
#: :func:`~auv_gym.fields.random_peaks_field`), checked before it is allocated.
MAX_FIELD_BYTES = 2 * 2**30


class UncertaintyField:
    """``R(p)`` on a rectilinear lon/lat grid, bilinearly interpolated (see the module
    docstring for the one rule every query follows).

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

    A field is immutable: its arrays are read-only and ``fill_value`` a read-only property.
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
        self.lon = as_axis("lon", lon)
        self.lat = as_axis("lat", lat)
        shape = (self.lat.size, self.lon.size)
        vals = np.asarray(values, dtype=np.float64)
        if vals.shape != shape:
            raise ValueError(f"values must have shape (ny, nx) = {shape}; got {vals.shape}")
        if not np.all(np.isfinite(vals)):
            raise ValueError("values must be finite everywhere (set land nodes to 0)")
        mask = np.zeros(shape, dtype=bool) if land is None else np.asarray(land)
        if mask.shape != shape:
            raise ValueError(f"land must have shape (ny, nx) = {shape}; got {mask.shape}")
        if not math.isfinite(fill_value):
            raise ValueError(f"fill_value must be finite; got {fill_value!r}")
        self.values: FloatArray = vals
        self.land: BoolArray = mask.astype(bool)
        self.name = str(name)
        self._fill_value = float(fill_value)
        self.metadata: dict[str, Any] = dict(metadata or {})
        self._build_queries()

    def _build_queries(self) -> None:
        for arr in (self.lon, self.lat, self.values, self.land):
            arr.setflags(write=False)
        self._value_at = self.vector_function()
        self._land_at = vector_lookup(self.lon, self.lat, self.land, nearest=True, fill=False)

    def __getstate__(self) -> dict[str, Any]:
        # The queries are closures (not picklable): pickle and deepcopy rebuild them.
        state = self.__dict__.copy()
        del state["_value_at"], state["_land_at"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._build_queries()

    # ----------------------------------------------------------------------------- queries
    @property
    def fill_value(self) -> float:
        """``R`` outside the grid (read-only: the queries are built once, in ``__init__``)."""
        return self._fill_value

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

    def _inside(self, x: FloatArray, y: FloatArray) -> BoolArray:
        return inside_box(self.bounds, x, y)

    @staticmethod
    def _split(points: ArrayLike) -> tuple[FloatArray, FloatArray]:
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[-1:] != (2,):
            raise ValueError(f"points must have shape (..., 2) as (lon, lat); got {pts.shape}")
        return pts[..., 0], pts[..., 1]

    def __call__(self, points: ArrayLike) -> FloatArray:
        """Bilinear ``R`` at ``points`` of shape ``(..., 2)``; returns shape ``(...)``.

        On the cell ``[lon_i, lon_{i+1}] x [lat_j, lat_{j+1}]`` with fractions ``tx, ty``:
        ``R = (1-tx)(1-ty) v_ji + tx(1-ty) v_j,i+1 + (1-tx) ty v_j+1,i + tx ty v_j+1,i+1``.
        NaN coordinates raise ``ValueError``; points outside the grid get ``fill_value``.
        """
        return self._value_at(*self._split(points))

    def land_at(self, points: ArrayLike) -> BoolArray:
        """Land mask at the grid node nearest each point; ``(..., 2) -> (...)``.

        Points outside the grid are not land (there is no coastline data there); NaN
        coordinates raise ``ValueError``.
        """
        return np.asarray(self._land_at(*self._split(points)), dtype=bool)

    def contains(self, points: ArrayLike) -> BoolArray:
        """Whether points of shape ``(..., 2)`` lie inside the grid's lon/lat box (NaN
        coordinates raise ``ValueError``)."""
        return self._inside(*self._split(points))

    def vector_function(
        self, *, assume_inside: bool = False
    ) -> Callable[[FloatArray, FloatArray], FloatArray]:
        """``R(lon, lat)`` for 1-D arrays ``(B,)``, equal to :meth:`__call__`, with less overhead
        (no stacking of the coordinates); used for batches of candidate moves in the annealing
        loop. ``assume_inside=True`` skips the outside-the-grid test and the clipping (the
        caller guarantees every point is inside, so NaN is excluded too); otherwise NaN
        coordinates raise ``ValueError``.
        """

        return vector_lookup(
            self.lon,
            self.lat,
            self.values,
            nearest=False,
            fill=self.fill_value,
            assume_inside=assume_inside,
        )

    def scalar_function(self) -> Callable[[float, float], float]:
        """A pure-Python ``R(lon, lat) -> float`` equal to :meth:`__call__` for one point.

        For the annealing inner loop, where a NumPy call per point would cost more than the
        arithmetic: the grid is held as a flat list. NaN coordinates raise ``ValueError``.
        """
        lookup = scalar_lookup(self.lon, self.lat, self.values, nearest=False, fill=self.fill_value)
        return cast(Callable[[float, float], float], lookup)

    def scalar_land_function(self) -> Callable[[float, float], bool]:
        """A pure-Python ``land(lon, lat) -> bool`` equal to :meth:`land_at` for one point
        (NaN coordinates raise ``ValueError``)."""
        lookup = scalar_lookup(self.lon, self.lat, self.land, nearest=True, fill=False)
        return cast(Callable[[float, float], bool], lookup)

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
        archive, a damaged one (any kind of damage: each member's header is checked before
        its data are read), a missing array, ``meta`` not a JSON object, mismatched shapes,
        a non-finite value at a sea node -- raises one ``ValueError`` naming the file; a
        missing file raises ``FileNotFoundError``.
        """
        p = Path(path)
        args = read_field_npz(p)
        try:
            return cls(**args)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{p}: {exc}") from exc

    def to_npz(self, path: str | os.PathLike[str], *, dtype: type = np.float64) -> None:
        """Write the field atomically as a compressed ``.npz`` (``dtype`` for ``values``)."""
        meta = dict(self.metadata, name=self.name, fill_value=self.fill_value)
        write_field_npz(path, self.lon, self.lat, self.values.astype(dtype), self.land, meta)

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

        ``lon``/``lat``: 2-D ``(eta, xi)`` arrays (ROMS ``lon_rho``, ``lat_rho``) of a
        rectilinear grid (rows of ``lon`` and columns of ``lat`` equal within ``atol``) or
        1-D axes. ``variable`` must be ``(eta, xi)`` after dropping length-1 dimensions
        (e.g. ``ocean_time``). A latitude axis stored north-to-south is flipped.

        ``mask`` (optional; ROMS convention 1 sea, 0 land; land nodes get ``R = 0``):
        ``"auto"`` (default) uses ``mask_rho`` if the file has it, else every node is sea;
        a variable name requires that variable; ``None`` ignores any mask.

        Needs ``xarray`` (the ``netcdf`` extra) and a backend chosen by ``engine``
        (``scipy`` reads NetCDF3; ``netCDF4``/``h5netcdf`` NetCDF4). A missing variable,
        mismatched shapes, a non-finite value at a sea node or a file the backend cannot
        read (truncated, garbled) raise ``ValueError`` naming the file; a missing file
        raises ``FileNotFoundError``.
        """
        p = Path(path)
        lon1, lat1, vals, land = read_field_netcdf(p, variable, lon, lat, mask, engine, atol)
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
        lon, lat = as_axis("lon", lon), as_axis("lat", lat)
        nodes, k = lon.size * lat.size, c.shape[0]
        check_memory("lon, lat, centers", 8.0 * nodes * (2 * k + 4), MAX_FIELD_BYTES,
                     f"{lat.size} x {lon.size} nodes x ({k} peaks x 2 + 4) float64")  # fmt: skip
        x, y = np.meshgrid(lon, lat)
        d2 = (x[..., None] - c[:, 0]) ** 2 + (y[..., None] - c[:, 1]) ** 2
        vals = background + np.sum(h * np.exp(-d2 / (2.0 * s**2)), axis=-1)
        meta = {"centers": c.tolist(), "heights": h.tolist(), "sigmas": s.tolist()}
        return cls(lon, lat, vals, land, name=name, metadata=meta)
