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
    if b > _ADD_BLOCK or g < 2:
        return np.asarray(inner.reshape(-1, g, b, g, b).mean(axis=(2, 4)), dtype=np.float32)
    return _added_means(inner, b)


def _added_means(inner: NDArray[np.float32], b: int) -> NDArray[np.float32]:
    """``(n, gj, gi)`` block means of ``inner`` ``(n, gj b, gi b)`` by the explicit adds of
    :func:`block_means` (each block by the same adds whatever the raster around it, so a
    window of blocks gets the whole map's numbers)."""
    n, hh, ww = inner.shape
    r = inner.reshape(n, hh // b, b, ww // b, b)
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
    the patch and than a site's stencil), so a patch point or a stencil cell never leaves
    it. Patch point ``m`` of a vehicle in cell ``(j, i)`` with heading ``theta`` reads cell
    ``(j + dj_m, i + di_m)``, where ``(di, dj)`` round the offset rotated by the centre of
    ``theta``'s bin (:data:`HEADING_BINS` bins) to whole cells: a nearest-cell reading,
    within a cell of the exact point. A new site recomputes only the map blocks its
    stencil can reach (the same adds as the whole map, so the same numbers).
    """

    def __init__(self, n: int, config: InformativeConfig, fields: FieldBank) -> None:
        self.config, self.fields = config, fields
        self.space = observation_space(config, fields)
        self._low, self._high = state_bounds(fields)
        (h, w), (cw, chh) = fields.shape, fields.cell
        k, s = config.patch_size, config.patch_spacing
        # a site's stencil: the cells within ceil(d_r / cell) + 1 (capped: the box is h x w)
        rx = min(math.ceil(config.d_r / cw) + 1, w)
        ry = min(math.ceil(config.d_r / chh) + 1, h)
        reach = s * (k - 1) / 2 * math.sqrt(2.0)
        self.pad = pad = max(int(math.ceil(reach / min(cw, chh))) + 2, rx + 1, ry + 1)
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
        di = np.rint((fwd * c - left * sn) / cw).astype(np.intp)
        dj = np.rint((fwd * sn + left * c) / chh).astype(np.intp)
        # the patch indices in int32 where the rasters allow: the adds cost half as much,
        # the gather the same
        itype = np.int32 if n * self.hp * wp < 2**31 else np.intp
        self._offsets = (dj * wp + di).astype(itype)  # (bins, k^2) flat offsets
        oj, oi = np.meshgrid(np.arange(-ry, ry + 1), np.arange(-rx, rx + 1), indexing="ij")
        self._stencil = (oj.ravel(), oi.ravel(), oj.ravel() * wp + oi.ravel())
        self._gb, self._reach = (g, b), (ry, rx)
        #: flat index of each vehicle's cell (0, 0) (inside the border)
        self._origin = np.arange(n, dtype=np.intp) * (self.hp * wp) + (pad * wp + pad)
        self._origin_i = self._origin.astype(itype)
        self._window = _map_window(g, b, ry, rx, wp)
        self._field_maps = None if self._window is None else block_means(fields.raster, g, b)
        # scratch of the patch lookup: large fresh arrays cost more than the arithmetic
        self._idx = np.empty((n, k * k), dtype=itype)
        self._vals = np.empty((n, k * k), dtype=np.float32)
        self._state = np.empty((n, self._n_state), dtype=np.float32)

    def _cells(self, x: Any, y: Any) -> tuple[Any, Any]:
        """Raster cell (j, i) of each point, unpadded (may be outside ``0..H-1``)."""
        x0, _, y0, _ = self.fields.bounds
        cw, chh = self.fields.cell
        return np.floor((y - y0) / chh).astype(np.intp), np.floor((x - x0) / cw).astype(np.intp)

    def restart(self, idx: Any, fields: Any) -> None:
        """Fresh rasters (and maps) of fields ``fields[j]`` for the vehicles ``idx``, before
        their first site (:meth:`add_sites`)."""
        p = self.pad
        h, w = self.fields.shape
        self.remaining[idx, p : p + h, p : p + w] = self.fields.raster[fields]
        if self._field_maps is not None:
            self.map[idx] = self._field_maps[fields]

    def add_sites(
        self, idx: NDArray[np.intp], x: NDArray[np.float64], y: NDArray[np.float64]
    ) -> None:
        """Zero the raster cells whose centre is within ``d_r`` of a new site (``idx[j]``,
        one site each, at ``x[j], y[j]``, inside the box) and update those vehicles' map."""
        f = self.fields
        x0, _, y0, _ = f.bounds
        cw, chh = f.cell
        j0, i0 = self._cells(x, y)
        oj, oi, flat = self._stencil
        ci = i0[:, None] + oi
        cj = j0[:, None] + oj
        near = (
            np.hypot(x0 + (ci + 0.5) * cw - x[:, None], y0 + (cj + 0.5) * chh - y[:, None])
            <= self.config.d_r
        )
        # stencil cells off the box lie in the border, whose forbidden -1 stays as it is
        cells_at = (self._origin[idx] + j0 * self.wp + i0)[:, None] + flat
        raster = self.remaining.reshape(-1)
        cells = raster.take(cells_at)
        near &= cells > 0.0
        raster[cells_at] = np.where(near, np.float32(0.0), cells)
        if self._window is None:
            p = self.pad
            h, w = f.shape
            self.map[idx] = block_means(self.remaining[idx, p : p + h, p : p + w], *self._gb)
        else:
            self._update_map(idx, j0, i0)

    def _update_map(self, idx: NDArray[np.intp], j0: Any, i0: Any) -> None:
        """Recompute the window of map blocks that the stencils at cells ``(j0, i0)`` reach."""
        assert self._window is not None
        g, b = self._gb
        nbj, nbi, cells = self._window
        ry, rx = self._reach
        bj = np.minimum(np.maximum((j0 - ry) // b, 0), g - nbj)
        bi = np.minimum(np.maximum((i0 - rx) // b, 0), g - nbi)
        start = self._origin[idx] + (bj * b) * self.wp + bi * b
        win = self.remaining.reshape(-1).take(start[:, None, None] + cells)
        rows = bj[:, None, None] + np.arange(nbj)[:, None]
        cols = bi[:, None, None] + np.arange(nbi)
        self.map[idx[:, None, None], rows, cols] = _added_means(win, b)

    def patch(self, x: Any, y: Any, theta: Any) -> NDArray[np.float32]:
        """``(n, k^2)``: the raster at the patch points (see the class docstring)."""
        h, w = self.fields.shape
        x0, _, y0, _ = self.fields.bounds
        cw, chh = self.fields.cell
        j = np.floor((y - y0) / chh).astype(self._idx.dtype)  # as _cells, in the index type
        i = np.floor((x - x0) / cw).astype(self._idx.dtype)
        # a vehicle leaves the box by at most a step (ufuncs: np.clip's overhead is larger)
        np.minimum(np.maximum(j, -1, out=j), h, out=j)
        np.minimum(np.maximum(i, -1, out=i), w, out=i)
        j *= self.wp
        j += i
        j += self._origin_i  # the flat index of each vehicle's cell
        b = ((theta + math.pi) * (HEADING_BINS / (2 * math.pi))).astype(np.intp)
        np.minimum(np.maximum(b, 0, out=b), HEADING_BINS - 1, out=b)
        np.add(self._offsets[b], j[:, None], out=self._idx)
        self.remaining.reshape(-1).take(self._idx, out=self._vals, mode="clip")  # in range
        ns = self._n_state
        out = self.buffer[:, ns : ns + self._k2]
        out[...] = self._vals
        return out

    def observe(self, state: tuple[Any, ...], x: Any, y: Any, theta: Any, copy: bool = True) -> Any:
        """The observation from the state entries' columns (``(n,)`` each): new arrays, or
        with ``copy=False`` the internal buffers, which the next step overwrites (fresh
        large arrays cost more than the step itself)."""
        ns = self._n_state
        st = self._state  # compact scratch: one pass over the wide buffer's rows, not nine
        for k, col in enumerate(state):
            st[:, k] = col
        # clipping after the cast to float32 is clipping before it (rounding is monotone
        # and the bounds are float32 numbers)
        np.maximum(st, self._low, out=st)
        np.minimum(st, self._high, out=st)
        head = self.buffer[:, :ns]
        head[...] = st
        self.patch(x, y, theta)
        if self.config.obs_type == "dict":
            n = self.buffer.shape[0]
            k, g = self.config.patch_size, self.config.map_size
            views = {
                "state": head,
                "patch": self.buffer[:, ns : ns + self._k2].reshape(n, 1, k, k),
                "map": self.map.reshape(n, 1, g, g),
            }
            return {key: v.copy() for key, v in views.items()} if copy else views
        return self.buffer.copy() if copy else self.buffer


def _map_window(g: int, b: int, ry: int, rx: int, wp: int) -> tuple[int, int, Any] | None:
    """``(nbj, nbi, offsets)``: the blocks (rows, columns) of a window that holds every
    stencil of radius ``(ry, rx)`` cells, and its cells' flat offsets; ``None`` where the
    map is recomputed whole (NumPy's reduction, ``b > 7`` or ``g < 2``, or a window as
    wide as the map)."""
    nbj, nbi = -(-2 * ry // b) + 1, -(-2 * rx // b) + 1
    if b > _ADD_BLOCK or g < 2 or nbj >= g or nbi >= g:
        return None
    oj, oi = np.meshgrid(np.arange(nbj * b), np.arange(nbi * b), indexing="ij")
    return nbj, nbi, oj * wp + oi
