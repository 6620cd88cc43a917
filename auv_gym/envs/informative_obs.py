"""Observation of ``AUVInformative-v0`` (MODEL.md §6): the state vector, the egocentric
patch and the global map of *remaining* information, read from a per-vehicle raster that
is updated only when a site is added."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from auv_gym.envs.common import CURRENT_OBS_CAP
from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.envs.informative_fields import FORBIDDEN, FieldBank

#: Names of the state entries (the flat observation's first entries).
STATE_NAMES = ("r", "phi", "time_left", "current_forward", "current_left", "x", "y", "cos", "sin")


def state_bounds(fields: FieldBank) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Bounds of the 9 state entries (``r`` up to the box diagonal; position may leave
    [0, 1] by one step before the episode ends, so it is bounded by [-1, 2])."""
    x0, x1, y0, y1 = fields.bounds
    r_hi = 2.0 * math.hypot(x1 - x0, y1 - y0)
    c = CURRENT_OBS_CAP
    low = np.array([0, -math.pi, 0, -c, -c, -1, -1, -1, -1], dtype=np.float32)
    high = np.array([r_hi, math.pi, 1, c, c, 2, 2, 1, 1], dtype=np.float32)
    return low, high


def observation_space(config: InformativeConfig, fields: FieldBank) -> spaces.Space[Any]:
    """A flat ``Box`` (9 + k^2 + G^2) or a ``Dict`` of ``state`` (9,), ``patch`` (1, k, k)
    and ``map`` (1, G, G), float32; information entries lie in [-1, max R]."""
    low, high = state_bounds(fields)
    k, g = config.patch_size, config.map_size
    top = max(1.0, fields.max_value)
    if config.obs_type == "dict":
        return spaces.Dict(
            {
                "state": spaces.Box(low, high, dtype=np.float32),
                "patch": spaces.Box(FORBIDDEN, top, (1, k, k), dtype=np.float32),
                "map": spaces.Box(FORBIDDEN, top, (1, g, g), dtype=np.float32),
            }
        )
    n_info = k * k + g * g
    return spaces.Box(
        np.concatenate([low, np.full(n_info, FORBIDDEN, dtype=np.float32)]),
        np.concatenate([high, np.full(n_info, top, dtype=np.float32)]),
        dtype=np.float32,
    )


#: Largest block side whose means :func:`block_means` sums by explicit adds.
_ADD_BLOCK = 7


def block_means(inner: NDArray[np.float32], g: int, b: int) -> NDArray[np.float32]:
    """``(n, g, g)`` means of the ``b x b`` blocks of ``inner`` ``(n, g b, g b)``: NumPy's
    ``mean(axis=(2, 4))`` of the blocks, bit for bit: for ``g >= 2`` and ``b <= 7`` NumPy
    sums each block's rows in order, then the row sums in order, which explicit adds
    repeat at a tenth of the cost of its multi-axis reduction on a few rasters (a single
    block, ``g = 1``, and ``b > 7`` take NumPy's own reduction)."""
    r = inner.reshape(-1, g, b, g, b)
    if b > _ADD_BLOCK or g < 2:
        return np.asarray(r.mean(axis=(2, 4)), dtype=np.float32)
    cols = r[..., 0].copy()
    for k in range(1, b):
        cols += r[..., k]
    out = cols[:, :, 0].copy()
    for k in range(1, b):
        out += cols[:, :, k]
    out /= np.float32(b * b)
    return out


#: Headings are binned for the patch lookup: each bin has its rotated cell offsets.
HEADING_BINS = 128


class Observer:
    """Per-vehicle remaining-information raster, its block means and the patch lookup.

    The raster ``(n, H + 2 P, W + 2 P)`` has a border of ``P`` forbidden cells (wider than
    the patch), so a patch point never leaves it. Patch point ``m`` of a vehicle in cell
    ``(j, i)`` with heading ``theta`` reads cell ``(j + dj_m, i + di_m)``, where ``(di, dj)``
    round the offset rotated by the centre of ``theta``'s bin (:data:`HEADING_BINS` bins)
    to whole cells: a nearest-cell reading, within a cell of the exact point.
    """

    def __init__(self, n: int, config: InformativeConfig, fields: FieldBank) -> None:
        self.config, self.fields = config, fields
        self.space = observation_space(config, fields)
        self._low, self._high = state_bounds(fields)
        (h, w), (cw, chh) = fields.shape, fields.cell
        k, s = config.patch_size, config.patch_spacing
        reach = s * (k - 1) / 2 * math.sqrt(2.0)
        self.pad = pad = int(math.ceil(reach / min(cw, chh))) + 2
        self.wp = wp = w + 2 * pad
        self.hp = h + 2 * pad
        self.remaining = np.full((n, self.hp, wp), FORBIDDEN, dtype=np.float32)
        g, b = config.map_size, config.map_block
        self._n_state, self._k2 = len(STATE_NAMES), k * k
        self.buffer = np.zeros((n, self._n_state + k * k + g * g), dtype=np.float32)
        #: the map, a view into the flat observation buffer (written only on new sites)
        self.map = self.buffer[:, self._n_state + k * k :].reshape(n, g, g)
        a = (np.arange(k, dtype=np.float64) - (k - 1) / 2) * s
        fwd, left = (m.ravel() for m in np.meshgrid(a, a, indexing="ij"))
        th = (np.arange(HEADING_BINS) + 0.5) * (2 * math.pi / HEADING_BINS) - math.pi
        c, sn = np.cos(th)[:, None], np.sin(th)[:, None]
        di = np.rint((fwd * c - left * sn) / cw).astype(np.int64)
        dj = np.rint((fwd * sn + left * c) / chh).astype(np.int64)
        # (bins, k^2) flat offsets; int32 halves the gather of a step's offset rows
        self._offsets = (dj * wp + di).astype(np.int32)
        rx = math.ceil(config.d_r / cw) + 1
        ry = math.ceil(config.d_r / chh) + 1
        oj, oi = np.meshgrid(np.arange(-ry, ry + 1), np.arange(-rx, rx + 1), indexing="ij")
        self._stencil = (oj.ravel(), oi.ravel())
        self._gb = (g, b)
        self._base = np.arange(n, dtype=np.int64) * (self.hp * wp)
        # scratch of the patch lookup: large fresh arrays cost more than the arithmetic
        self._idx = np.empty((n, k * k), dtype=np.int64)
        self._vals = np.empty((n, k * k), dtype=np.float32)

    def _cells(self, x: Any, y: Any) -> tuple[Any, Any]:
        """Raster cell (j, i) of each point, unpadded (may be outside ``0..H-1``)."""
        x0, _, y0, _ = self.fields.bounds
        cw, chh = self.fields.cell
        return np.floor((y - y0) / chh).astype(np.int64), np.floor((x - x0) / cw).astype(np.int64)

    def reset_many(self, idx: Any, fields: Any, x: Any, y: Any) -> None:
        """Fresh rasters for the vehicles ``idx`` (field ``fields[j]``, first site at the
        start ``x[j], y[j]``)."""
        p = self.pad
        h, w = self.fields.shape
        self.remaining[idx, p : p + h, p : p + w] = self.fields.raster[fields]
        self.add_sites(idx, x, y)

    def add_sites(
        self, idx: NDArray[np.intp], x: NDArray[np.float64], y: NDArray[np.float64]
    ) -> None:
        """Zero the raster cells whose centre is within ``d_r`` of a new site (``idx[j]`` at
        ``x[j], y[j]``) and recompute those vehicles' map."""
        f = self.fields
        x0, _, y0, _ = f.bounds
        (cw, chh), (h, w) = f.cell, f.shape
        j0, i0 = self._cells(x, y)
        ci = i0[:, None] + self._stencil[1]
        cj = j0[:, None] + self._stencil[0]
        ok = (ci >= 0) & (ci < w) & (cj >= 0) & (cj < h)
        ok &= (
            np.hypot(x0 + (ci + 0.5) * cw - x[:, None], y0 + (cj + 0.5) * chh - y[:, None])
            <= self.config.d_r
        )
        rows = np.broadcast_to(idx[:, None], ci.shape)[ok]
        jj, ii = cj[ok] + self.pad, ci[ok] + self.pad
        cells = self.remaining[rows, jj, ii]
        self.remaining[rows, jj, ii] = np.where(cells > 0.0, 0.0, cells)
        p = self.pad
        self.map[idx] = block_means(self.remaining[idx, p : p + h, p : p + w], *self._gb)

    def patch(self, x: Any, y: Any, theta: Any) -> NDArray[np.float32]:
        """``(n, k^2)``: the raster at the patch points (see the class docstring)."""
        h, w = self.fields.shape
        j, i = self._cells(x, y)
        p = self.pad
        # a vehicle leaves the box by at most a step (ufuncs: np.clip's overhead is larger)
        np.minimum(np.maximum(j, -1, out=j), h, out=j)
        np.minimum(np.maximum(i, -1, out=i), w, out=i)
        centre = self._base + (j + p) * self.wp + (i + p)
        b = ((theta + math.pi) * (HEADING_BINS / (2 * math.pi))).astype(np.int64)
        np.minimum(np.maximum(b, 0, out=b), HEADING_BINS - 1, out=b)
        np.add(self._offsets[b], centre[:, None], out=self._idx)
        self.remaining.reshape(-1).take(self._idx, out=self._vals, mode="clip")  # in range
        ns = self._n_state
        out = self.buffer[:, ns : ns + self._k2]
        out[...] = self._vals
        return out

    def observe(
        self, state: NDArray[np.float64], x: Any, y: Any, theta: Any, copy: bool = True
    ) -> Any:
        """The observation: new arrays, or with ``copy=False`` the internal buffers, which
        the next step overwrites (fresh large arrays cost more than the step itself)."""
        ns = self._n_state
        np.maximum(state, self._low, out=state)
        np.minimum(state, self._high, out=state)
        self.buffer[:, :ns] = state
        self.patch(x, y, theta)
        if self.config.obs_type == "dict":
            n = self.buffer.shape[0]
            k, g = self.config.patch_size, self.config.map_size
            views = {
                "state": self.buffer[:, :ns],
                "patch": self.buffer[:, ns : ns + self._k2].reshape(n, 1, k, k),
                "map": self.map.reshape(n, 1, g, g),
            }
            return {key: v.copy() for key, v in views.items()} if copy else views
        return self.buffer.copy() if copy else self.buffer
