"""The solved world-frame leg: tables, interpolating queries, save and load (docs/MODEL.md §5).

A leg file is a ``.npz`` archive readable with ``allow_pickle=False``: the grid, the tables,
the convergence history, a JSON header (config, leg, resolution, current identity,
convergence data, format version) and a SHA-256 checksum over all of it (each member's
dtype, shape and bytes: :func:`auv_gym.npz_archive.npz_member_checksum`), so that a
damaged file is refused with one ``ValueError`` naming it. Files of versions 1 and 2
(whose checksum left the dtype out) are still read, verified the old way, if every
member's header is exactly what their writer produced (little-endian float64 or text, C
order); their ``error_bound`` was an estimate, not a bound, and is read as NaN.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from auv_gym.hjb.archive import Damage, SolutionArchive
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.world.chain import check_handover
from auv_gym.npz_archive import (
    ArchiveError,
    NpyHeader,
    NpzArchive,
    as_path,
    npz_checksum,
    npz_member_checksum,
)

#: Version 3: the checksum covers each member's dtype and shape; ``error_bound`` is a bound.
LEG_FORMAT_VERSION = 3
#: Older versions still read (version 1 had no handover: the target ball, ``delta``).
_READS_VERSIONS = (1, 2, 3)
_ARRAYS = ("xs", "ys", "thetas", "value", "control", "history")
_META_FLOATS = ("margin", "h", "tol", "residual", "change", "error_bound", "wall_time")
_META_INTS = ("n_theta", "sweeps", "total_sweeps", "levels")


def trilinear(
    table: np.ndarray,
    x0: float,
    y0: float,
    h: float,
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
) -> np.ndarray:
    """Interpolate an ``(n_theta, nx, ny)`` table at points of one broadcast shape.

    Nodes are ``x0 + i h``, ``y0 + j h`` and ``-pi + k 2 pi / n_theta`` (periodic); ``x``
    and ``y`` are clamped into the box.
    """
    nt, nx, ny = table.shape
    fx = np.clip((x - x0) / h, 0.0, nx - 1.0)
    fy = np.clip((y - y0) / h, 0.0, ny - 1.0)
    i0 = np.minimum(fx.astype(np.int64), nx - 2)
    j0 = np.minimum(fy.astype(np.int64), ny - 2)
    tx = fx - i0
    ty = fy - j0
    ft = np.mod(theta + math.pi, 2.0 * math.pi) * (nt / (2.0 * math.pi))
    k0f = np.floor(ft)
    tk = ft - k0f
    k0 = k0f.astype(np.int64) % nt
    k1 = (k0 + 1) % nt
    out = np.zeros(np.shape(tx))
    for k, wk in ((k0, 1.0 - tk), (k1, tk)):
        for di, wi in ((0, 1.0 - tx), (1, tx)):
            for dj, wj in ((0, 1.0 - ty), (1, ty)):
                out += table[k, i0 + di, j0 + dj] * (wk * wi * wj)
    return out


@dataclass(frozen=True, eq=False)
class LegSolution(SolutionArchive):
    """Value and feedback of the world-frame chain for one leg (docs/MODEL.md §5).

    - ``config`` -- the physics (``v, sigma, epsilon, rho_min, delta, boundary_penalty``);
      its relative-grid fields are unused.
    - ``start``, ``target`` -- ``(2,)`` leg end points; ``current_key`` -- the caller's
      identity of the current field (``"none"`` without current).
    - ``margin``, ``h``, ``n_theta`` -- box margin, grid step in ``x`` and ``y``, headings.
    - ``xs`` ``(nx,)``, ``ys`` ``(ny,)`` -- nodes ``x0 + i h``, ``y0 + j h`` (the target is a
      node); ``thetas`` ``(n_theta,)`` -- ``-pi + k 2 pi / n_theta``.
    - ``value``, ``control`` -- ``(n_theta, nx, ny)``, indexed ``[k, i, j]``: cost-to-go
      ``V`` (0 in the target ball, ``boundary_penalty`` on the box edge) and the minimising
      control in ``[-1, 1]``.
    - ``handover`` -- radius of the ball around the target whose nodes hold the
      relative-coordinate HJB value ``V(r, phi)`` (the chain hands over to that feedback
      there); ``None`` or ``delta``: the target ball itself (``V = 0``).
    - Convergence: ``sweeps`` (Gauss–Seidel sweeps on the finest grid), ``total_sweeps``
      (all levels), ``levels`` (grids solved, coarse to fine), ``tol`` (stopping change),
      ``change`` (last sweep's sup-norm change), ``residual`` (``max |min_u T_u V - V|``),
      ``error_bound`` (a proven bound on ``max |V - V*|`` from the residual:
      :func:`auv_gym.hjb.world.chain.leg_error_bound`; NaN for files before version 3),
      ``wall_time`` (s), ``history`` (finest-grid changes per sweep).
    """

    config: HJBConfig
    start: np.ndarray
    target: np.ndarray
    current_key: str
    margin: float
    h: float
    n_theta: int
    xs: np.ndarray
    ys: np.ndarray
    thetas: np.ndarray
    value: np.ndarray
    control: np.ndarray
    tol: float = math.nan
    sweeps: int = 0
    total_sweeps: int = 0
    levels: int = 1
    change: float = math.nan
    residual: float = math.nan
    error_bound: float = math.nan
    wall_time: float = math.nan
    history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    handover: float | None = None

    @property
    def hands_over(self) -> bool:
        """Whether the table hands over to the relative-coordinate feedback (a ball of
        radius ``handover > delta`` around the target holds its values)."""
        return self.handover is not None and self.handover > self.config.delta

    def __post_init__(self) -> None:
        shape = (self.n_theta, np.size(self.xs), np.size(self.ys))
        for name, arr in (("value", self.value), ("control", self.control)):
            if np.shape(arr) != shape:
                raise ValueError(f"{name} must have shape {shape}; got {np.shape(arr)}")
        if np.shape(self.thetas) != (self.n_theta,):
            raise ValueError(
                f"thetas must have shape ({self.n_theta},); got {np.shape(self.thetas)}"
            )
        for name, arr in (("value", self.value), ("control", self.control)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} holds non-finite entries (NaN or inf)")
        if np.any(np.abs(self.control) > 1.0):
            raise ValueError("control holds entries outside [-1, 1]")
        cfg = self.config
        if self.handover is not None:
            check_handover(cfg, self.handover)
        for name in ("start", "target"):
            if np.shape(getattr(self, name)) != (2,):
                raise ValueError(
                    f"{name} must have shape (2,); got {np.shape(getattr(self, name))}"
                )
        for name in (*_ARRAYS, "start", "target"):
            arr = getattr(self, name)
            if isinstance(arr, np.ndarray):
                arr.setflags(write=False)

    # -- queries ----------------------------------------------------------------------------
    def _query(self, table: np.ndarray, x: Any, y: Any, theta: Any) -> np.ndarray:
        xa, ya, ta = np.broadcast_arrays(
            np.asarray(x, dtype=np.float64),
            np.asarray(y, dtype=np.float64),
            np.asarray(theta, dtype=np.float64),
        )
        if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(ya)) and np.all(np.isfinite(ta))):
            raise ValueError("x, y and theta must be finite")
        return trilinear(table, float(self.xs[0]), float(self.ys[0]), self.h, xa, ya, ta)

    def value_at(self, x: Any, y: Any, theta: Any) -> np.ndarray:
        """``V(x, y, theta)``, trilinear, periodic in ``theta``; ``x, y`` clamped to the box.

        Broadcasting; returns an array of the broadcast shape.
        """
        return self._query(self.value, x, y, theta)

    def control_at(self, x: Any, y: Any, theta: Any) -> np.ndarray:
        """Feedback ``u(x, y, theta)`` in ``[-1, 1]``: trilinear in the control table.

        The table (not the minimiser of an interpolated ``V``) is interpolated: the
        minimiser depends on differences of ``V`` across one heading step, of the order
        ``2 eps rho_min h_theta`` (3e-3 at the defaults), which interpolation would make
        noisy; the table is the chain's own feedback, as for :class:`HJBSolution`.
        """
        return np.clip(self._query(self.control, x, y, theta), -1.0, 1.0)

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(n_theta, nx, ny)``."""
        return (self.n_theta, int(np.size(self.xs)), int(np.size(self.ys)))

    # -- persistence (the frame: auv_gym.hjb.archive) -----------------------------------------
    ARRAYS: ClassVar[tuple[str, ...]] = _ARRAYS
    FILE_KIND: ClassVar[str] = "world-frame leg"

    def _meta(self) -> dict[str, Any]:
        meta: dict[str, Any] = {
            "format_version": LEG_FORMAT_VERSION,
            "start": [float(c) for c in self.start],
            "target": [float(c) for c in self.target],
            "current_key": self.current_key,
        }
        meta.update({k: float(getattr(self, k)) for k in _META_FLOATS})
        meta.update({k: int(getattr(self, k)) for k in _META_INTS})
        meta["handover"] = float(self.config.delta if self.handover is None else self.handover)
        return meta

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LegSolution:
        """Read a leg written by :meth:`save`.

        ``FileNotFoundError`` if there is no file; otherwise one ``ValueError`` naming the
        file for anything wrong with it (a path that cannot be read -- a folder, a FIFO or
        other special file, permission denied, a name too long: the OS reason is given,
        nothing is opened that could block --, not a readable ``.npz``, members missing or
        of the wrong kind or shape -- checked on each member's header before its data are
        read --, checksum mismatch -- it covers each member's dtype, byte order, Fortran
        order, shape and bytes --, another format version, bad metadata, non-finite tables
        or controls outside ``[-1, 1]``); a ``TypeError`` if ``path`` is not a ``str`` or
        ``os.PathLike``.
        """
        path = as_path(path)
        damage: Damage = (
            (
                (ArchiveError, ValueError, KeyError, TypeError, OverflowError),
                "is not a valid world-frame leg file",
            ),
        )
        return cls._read(path, cls._from_archive, damage)

    @classmethod
    def _from_archive(cls, archive: NpzArchive) -> LegSolution:
        names = ("config_json", "meta_json", "checksum", *_ARRAYS)
        missing = [k for k in names if k not in archive.names]
        if missing:
            raise ValueError(f"missing member(s) {missing}")
        texts = {k: archive.read_text(k) for k in ("config_json", "meta_json")}
        checksum = archive.read_text("checksum", max_chars=64)
        meta = json.loads(texts["meta_json"])
        if not isinstance(meta, dict):
            raise ValueError("meta_json is not a JSON object")
        if meta.get("format_version") not in _READS_VERSIONS:
            raise ValueError(
                f"format version {meta.get('format_version')!r}; this auv_gym reads "
                f"versions {list(_READS_VERSIONS)}"
            )
        data = _read_arrays(archive)
        data.update({k: np.array(v) for k, v in texts.items()})
        version = meta["format_version"]
        if checksum != _version_checksum(version, data, archive.headers):
            raise ValueError("its checksum does not match its contents")
        config = json.loads(texts["config_json"])
        if not isinstance(config, dict):
            raise ValueError("config_json is not a JSON object")
        fields: dict[str, Any] = {
            "config": HJBConfig.from_dict(config),
            "start": np.array(meta["start"], dtype=np.float64),
            "target": np.array(meta["target"], dtype=np.float64),
            "current_key": str(meta["current_key"]),
        }
        fields.update({k: float(meta[k]) for k in _META_FLOATS})
        fields.update({k: int(meta[k]) for k in _META_INTS})
        fields.update({k: data[k] for k in _ARRAYS})
        if "handover" in meta:
            fields["handover"] = float(meta["handover"])
        if version < 3:  # an estimate, not a bound
            fields["error_bound"] = math.nan
        _check_axes(fields)
        return cls(**fields)


def _check_axes(fields: dict[str, Any]) -> None:
    """``xs``, ``ys`` evenly spaced by ``h`` and ``thetas`` the ``n_theta`` headings, as the
    solver makes them (the queries interpolate on ``xs[0]``, ``ys[0]``, ``h``)."""
    h, n = fields["h"], fields["n_theta"]
    for name in ("xs", "ys"):
        a = fields[name]
        if a.size < 2 or not np.allclose(
            a, a[0] + h * np.arange(a.size), rtol=0.0, atol=1e-9 * max(1.0, abs(h))
        ):
            raise ValueError(f"{name} is not an axis evenly spaced by h = {h}")
    if fields["thetas"].shape != (n,) or n < 1:
        raise ValueError(f"thetas must have shape ({n},); got {fields['thetas'].shape}")
    thetas = -math.pi + (2.0 * math.pi / n) * np.arange(n)
    if not np.allclose(fields["thetas"], thetas, rtol=0.0, atol=1e-12):
        raise ValueError(f"thetas are not the {n} headings -pi + k 2 pi / n_theta")


def _version_checksum(
    version: int, data: dict[str, np.ndarray], headers: dict[str, NpyHeader]
) -> str:
    """The checksum a file of ``version`` must hold for ``data`` read with ``headers``.

    Before version 3 it left out the dtype: such a file is read only if every member's
    header is what its writer produced (``'<f8'`` or ``'<U'``, C order).
    """
    names = ("config_json", "meta_json", *_ARRAYS)
    if version >= 3:
        return npz_member_checksum(data, names, headers)
    for name in names:
        descr, fortran, _ = headers[name].fields()
        if fortran or not (descr == "<f8" or descr.startswith("<U")):
            raise ValueError(f"{name} has header ({descr!r}, fortran_order={fortran})")
    return npz_checksum(data, names)


#: Most nodes along one axis, and most sweeps in a history, read from a file.
_MAX_AXIS = 100_000
_MAX_HISTORY = 10_000_000


def _read_arrays(archive: NpzArchive) -> dict[str, np.ndarray]:
    """The float members; the tables' headers are checked against the axes before reading."""
    out = {k: archive.read(k, ndim=1, kinds="f", max_size=_MAX_AXIS) for k in _ARRAYS[:3]}
    out["history"] = archive.read("history", ndim=1, kinds="f", max_size=_MAX_HISTORY)
    shape = (out["thetas"].size, out["xs"].size, out["ys"].size)
    for name in ("value", "control"):
        out[name] = archive.read(name, shape=shape, kinds="f")
    return out
