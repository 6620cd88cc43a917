"""The grid-location rule every :class:`~auv_gym.fields.UncertaintyField` query follows.

One rule locates a point ``(x, y) = (lon, lat)`` on the grid, for every query (the
vectorised ones and the pure-Python scalar functions alike):

- the point is *inside* when ``lon[0] <= x <= lon[-1]`` and ``lat[0] <= y <= lat[-1]``;
  NaN coordinates raise ``ValueError`` naming ``points`` (NaN is never inside; ``+-inf``
  is simply outside);
- its cell ``(i, j)`` is ``[lon_i, lon_{i+1}] x [lat_j, lat_{j+1}]``, found by arithmetic on
  a uniformly spaced axis and by bisection otherwise, clamped to ``0..n-2`` (so the last
  node belongs to the last cell); the fractions ``tx = (x - lon_i) / (lon_{i+1} - lon_i)``
  and ``ty`` are clipped to ``[0, 1]``;
- ``R`` is bilinear in the cell and ``fill_value`` outside; land is the mask at the
  nearest node (``tx >= 0.5`` rounds up) and ``False`` outside.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

# Relative tolerance under which a coordinate axis counts as uniformly spaced (then a cell
# is found by arithmetic instead of bisection).
_UNIFORM_RTOL = 1e-9

NAN_POINTS = "points must not contain NaN coordinates"


def as_axis(name: str, axis: ArrayLike) -> FloatArray:
    """``axis`` as a ``(n,)`` float array, checked: 1-D, ``n >= 2``, finite, increasing."""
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


def uniform_step(axis: FloatArray) -> float | None:
    """The spacing of a uniformly spaced axis, ``None`` for a non-uniform one."""
    d = (float(axis[-1]) - float(axis[0])) / (axis.size - 1)
    return d if bool(np.allclose(np.diff(axis), d, rtol=_UNIFORM_RTOL, atol=0.0)) else None


def _cell_finder(axis: FloatArray) -> Callable[[FloatArray], NDArray[np.intp]]:
    """Vectorised cell index ``0..n-2`` of coordinates on ``axis`` (no NaN)."""
    step, last = uniform_step(axis), axis.size - 2
    if step is None:
        return lambda x: np.clip(np.searchsorted(axis, x, side="right") - 1, 0, last)
    x0 = float(axis[0])

    def find(x: FloatArray) -> NDArray[np.intp]:
        i = np.asarray((x - x0) / step)
        np.maximum(i, 0.0, out=i)  # also maps -inf to 0 before the cast
        np.minimum(i, last, out=i)
        return i.astype(np.intp)

    return find


def inside_box(
    bounds: tuple[float, float, float, float], x: FloatArray, y: FloatArray
) -> NDArray[np.bool_]:
    """Whether each point lies in ``bounds = (x0, x1, y0, y1)``; NaN raises ``ValueError``
    (checked only when some point is outside, which NaN always is)."""
    x0, x1, y0, y1 = bounds
    inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    if not np.all(inside) and (np.isnan(x).any() or np.isnan(y).any()):
        raise ValueError(NAN_POINTS)
    return np.asarray(inside, dtype=bool)


def vector_lookup(
    lon_axis: FloatArray,
    lat_axis: FloatArray,
    table: NDArray[Any],
    *,
    nearest: bool,
    fill: Any,
    assume_inside: bool = False,
) -> Callable[..., NDArray[Any]]:
    """The rule for coordinate arrays ``x, y`` (any equal shapes): ``f(x, y)`` is ``table``
    (``(ny, nx)``) interpolated bilinearly in each point's cell, or at the cell's nearest
    node when ``nearest``, and ``fill`` outside; NaN raises ``ValueError``.

    ``assume_inside=True``: the caller guarantees every point is inside (so none is NaN);
    the inside test and the clipping of ``tx, ty`` are skipped.

    ``table`` may also be a stack ``(F, ny, nx)`` of tables on the same axes; then
    ``f(x, y, offset)`` reads table ``f`` where ``offset = f * ny * nx`` (an integer array
    of the points' shape), by the same arithmetic as a single table.
    """
    nx, flat = lon_axis.size, table.ravel()
    bounds = (float(lon_axis[0]), float(lon_axis[-1]), float(lat_axis[0]), float(lat_axis[-1]))
    cell_x, cell_y = _cell_finder(lon_axis), _cell_finder(lat_axis)
    lon, lat = lon_axis, lat_axis

    def lookup(x: FloatArray, y: FloatArray, offset: Any = None) -> NDArray[Any]:
        inside = None if assume_inside else inside_box(bounds, x, y)
        i, j = cell_x(x), cell_y(y)
        tx = np.asarray((x - lon[i]) / (lon[i + 1] - lon[i]))
        ty = np.asarray((y - lat[j]) / (lat[j + 1] - lat[j]))
        if inside is not None:
            for t in (tx, ty):
                np.maximum(t, 0.0, out=t)
                np.minimum(t, 1.0, out=t)
        k = j * nx + i
        if offset is not None:
            k = k + offset
        if nearest:
            out = flat[k + (tx >= 0.5) + nx * (ty >= 0.5)]
        else:
            out = (1.0 - ty) * ((1.0 - tx) * flat[k] + tx * flat[k + 1]) + ty * (
                (1.0 - tx) * flat[k + nx] + tx * flat[k + nx + 1]
            )
        return out if inside is None else np.where(inside, out, fill)

    return lookup


def scalar_lookup(
    lon_axis: FloatArray,
    lat_axis: FloatArray,
    table: NDArray[Any],
    *,
    nearest: bool,
    fill: Any,
) -> Callable[[float, float], Any]:
    """The rule for one point in pure Python, with the lookup fused in (no call per step):
    ``f(x, y)`` is ``table`` (``(ny, nx)``) interpolated bilinearly in the point's cell, or
    at the cell's nearest node when ``nearest`` (``t >= 0.5`` rounds up), and ``fill``
    outside. NaN raises ``ValueError`` (tested only on the outside branch, which NaN
    always takes: no cost inside)."""
    nx, ny = lon_axis.size, lat_axis.size
    lon, lat, flat = lon_axis.tolist(), lat_axis.tolist(), table.ravel().tolist()
    x0, x1, y0, y1 = lon[0], lon[-1], lat[0], lat[-1]
    dx, dy = uniform_step(lon_axis), uniform_step(lat_axis)
    bl = bisect.bisect_right

    def lookup(x: float, y: float) -> Any:
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            if x != x or y != y:
                raise ValueError(NAN_POINTS)
            return fill
        i = min(int((x - x0) / dx), nx - 2) if dx is not None else min(bl(lon, x) - 1, nx - 2)
        j = min(int((y - y0) / dy), ny - 2) if dy is not None else min(bl(lat, y) - 1, ny - 2)
        tx = (x - lon[i]) / (lon[i + 1] - lon[i])
        ty = (y - lat[j]) / (lat[j + 1] - lat[j])
        tx = 0.0 if tx < 0.0 else (1.0 if tx > 1.0 else tx)
        ty = 0.0 if ty < 0.0 else (1.0 if ty > 1.0 else ty)
        k = j * nx + i
        if nearest:
            return flat[k + (tx >= 0.5) + nx * (ty >= 0.5)]
        return (1.0 - ty) * ((1.0 - tx) * flat[k] + tx * flat[k + 1]) + ty * (
            (1.0 - tx) * flat[k + nx] + tx * flat[k + nx + 1]
        )

    return lookup
