"""The solved feedback: tables, interpolating queries, save and load.

A solution file is a ``.npz`` archive readable with ``allow_pickle=False``: the arrays, the
config as canonical JSON, a format version and a SHA-256 checksum over all of it (each
member's dtype, shape and bytes: :func:`auv_gym.npz_archive.npz_member_checksum`), so that a
damaged file or one made for another config is refused with a clear ``ValueError``.
Queries that need a linear solve (:meth:`HJBSolution.hitting_time`,
:meth:`HJBSolution.feedback_cost`) are thin calls into :mod:`auv_gym.hjb.relative.policy`; this
module never imports the solvers.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from auv_gym.hjb.archive import Damage, SolutionArchive
from auv_gym.hjb.relative.chain import phi_grid, r_grid
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.relative.policy import evaluate_policy, expected_exit_time
from auv_gym.npz_archive import ArchiveError, NpzArchive, as_path

#: Version 2: the checksum covers each member's dtype and shape, and ``error_bound`` is a
#: proven bound. Version-1 files are refused (the cache re-solves them).
FORMAT_VERSION = 2
_ARRAYS = ("r", "phi", "value", "control", "history")


def _wrap_index(phi: np.ndarray, n_phi: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lower/upper periodic node index and weight of ``phi`` on ``-pi + j 2 pi / n_phi``."""
    f = np.mod(phi + math.pi, 2.0 * math.pi) * (n_phi / (2.0 * math.pi))
    j0f = np.floor(f)
    w = f - j0f
    j0 = j0f.astype(np.int64) % n_phi
    return j0, (j0 + 1) % n_phi, w


@dataclass(frozen=True, eq=False)
class HJBSolution(SolutionArchive):
    """Value function and feedback of the discrete HJB equation on an ``(r, phi)`` grid.

    - ``r`` -- ``(n_r + 1,)`` nodes from ``delta`` to ``r_max``.
    - ``phi`` -- ``(n_phi,)`` periodic nodes from ``-pi`` (step ``2 pi / n_phi``).
    - ``value`` -- ``(n_r + 1, n_phi)``: cost-to-go ``V`` (eq. 9 on the chain); row 0 is 0,
      the last row ``boundary_penalty`` (eq. 23).
    - ``control`` -- ``(n_r + 1, n_phi)``: minimising control of eq. 20 in ``[-1, 1]``
      (absorbing rows copy their interior neighbour).
    - ``method``, ``iterations`` (sweeps or policies), ``residual`` (final sup-norm Bellman
      residual ``max |min_u T_u V - V|``), ``error_bound`` (a proven bound on the iteration
      error ``max |V - V*|`` to the chain's fixed point, from the greedy policy's value and
      the residuals: :func:`auv_gym.hjb.relative.policy.value_error_bound`; round-off for policy
      iteration), ``wall_time`` (s), ``history`` (per
      iteration: the change for value iteration, the Bellman residual for policy iteration).
    """

    config: HJBConfig
    r: np.ndarray
    phi: np.ndarray
    value: np.ndarray
    control: np.ndarray
    method: str
    iterations: int = 0
    residual: float = math.nan
    error_bound: float = math.nan
    wall_time: float = math.nan
    history: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        shape = (self.config.n_r + 1, self.config.n_phi)
        for name, arr, want in (
            ("r", self.r, shape[:1]),
            ("phi", self.phi, shape[1:]),
            ("value", self.value, shape),
            ("control", self.control, shape),
        ):
            if np.shape(arr) != want:
                raise ValueError(
                    f"{name} must have shape {want} for this config; got {np.shape(arr)}"
                )
        if not np.all(np.isfinite(self.value)):
            raise ValueError("value must be finite at every node")
        if not np.all(np.abs(self.control) <= 1.0):  # also False for NaN
            raise ValueError("control must lie in [-1, 1] (and be finite) at every node")
        for arr in (self.r, self.phi, self.value, self.control, self.history):
            if isinstance(arr, np.ndarray):
                arr.setflags(write=False)

    @classmethod
    def from_tables(
        cls, config: HJBConfig, value: np.ndarray, control: np.ndarray, method: str = "given"
    ) -> HJBSolution:
        """A solution from ``(n_r + 1, n_phi)`` tables on ``config``'s grid (copied)."""
        return cls(
            config,
            r_grid(config),
            phi_grid(config),
            np.array(value, dtype=np.float64),
            np.array(control, dtype=np.float64),
            method,
        )

    # -- queries ----------------------------------------------------------------------------
    def _interpolate(self, table: np.ndarray, r: Any, phi: Any) -> np.ndarray:
        r_arr, phi_arr = np.broadcast_arrays(
            np.asarray(r, dtype=np.float64), np.asarray(phi, dtype=np.float64)
        )
        if not (np.all(np.isfinite(r_arr)) and np.all(np.isfinite(phi_arr))):
            raise ValueError("r and phi must be finite")
        cfg = self.config
        f = (np.clip(r_arr, cfg.delta, cfg.r_max) - cfg.delta) / cfg.h_r
        i0 = np.minimum(np.floor(f).astype(np.int64), cfg.n_r - 1)
        t = f - i0
        j0, j1, s = _wrap_index(phi_arr, cfg.n_phi)
        lo = table[i0, j0] * (1.0 - s) + table[i0, j1] * s
        hi = table[i0 + 1, j0] * (1.0 - s) + table[i0 + 1, j1] * s
        return lo * (1.0 - t) + hi * t

    def value_at(self, r: Any, phi: Any) -> np.ndarray:
        """``V(r, phi)`` by bilinear interpolation, periodic in ``phi``; broadcasting.

        ``r`` is clamped into ``[delta, r_max]`` (``V = 0`` inside the target ball and
        ``boundary_penalty`` beyond ``r_max``, as in eq. 23).
        """
        return self._interpolate(self.value, r, phi)

    def control_at(self, r: Any, phi: Any) -> np.ndarray:
        """Feedback ``u(r, phi)`` in ``[-1, 1]`` by bilinear interpolation of the table.

        Periodic in ``phi``; ``r`` is clamped into ``[delta, r_max]``; broadcasting.
        """
        return self._interpolate(self.control, r, phi)

    def hitting_time(self) -> np.ndarray:
        """``(n_r + 1, n_phi)`` expected exit time ``E[T]`` under this feedback (Fig. 5).

        Backward Kolmogorov equation ``L^u T + 1 = 0`` on the chain, ``T = 0`` at
        ``r = delta`` and at ``r = r_max``; one sparse direct solve.
        """
        return expected_exit_time(self.config, self.control)

    def feedback_cost(self, control: np.ndarray | None = None) -> np.ndarray:
        """``(n_r + 1, n_phi)`` cost-to-go (eq. 9, boundary eq. 23) of a feedback table.

        ``control`` defaults to this solution's; for it the result equals ``value`` up to
        round-off (policy evaluation of the optimal policy).
        """
        return evaluate_policy(self.config, self.control if control is None else control)

    # -- persistence (the frame: auv_gym.hjb.archive) -----------------------------------------
    ARRAYS: ClassVar[tuple[str, ...]] = _ARRAYS
    FILE_KIND: ClassVar[str] = "HJB solution"

    def _meta(self) -> dict[str, Any]:
        return {
            "format_version": FORMAT_VERSION,
            "method": self.method,
            "iterations": int(self.iterations),
            "residual": float(self.residual),
            "error_bound": float(self.error_bound),
            "wall_time": float(self.wall_time),
        }

    @classmethod
    def load(cls, path: str | os.PathLike[str], config: HJBConfig | None = None) -> HJBSolution:
        """Read a solution written by :meth:`save`.

        Raises ``FileNotFoundError`` if ``path`` does not exist and one ``ValueError``
        naming the file -- never another exception -- for anything else: a path that
        cannot be read (a folder, a FIFO or other special file, permission denied, a name
        too long: the OS reason is given; nothing is opened that could block), not a
        readable ``.npz`` (bad zip structure, corrupt compressed data, truncated, a
        non-``.npy`` member), a member missing, ``meta_json``/``config_json`` not a JSON
        object, a metadata field missing or of the wrong type, arrays of the wrong shape
        or dtype (checked on each member's header before its data are read), a checksum
        mismatch (it covers each member's dtype, byte order, Fortran order, shape and
        bytes), non-finite tables or controls outside ``[-1, 1]``; also for another format
        version or (when ``config`` is given) a file made for a different config (the
        differing fields are named). A ``TypeError`` if ``path`` is not a ``str`` or
        ``os.PathLike`` or ``config`` not ``None`` or an :class:`HJBConfig`.
        """
        path = as_path(path)
        if config is not None and not isinstance(config, HJBConfig):
            raise TypeError(f"config must be None or an HJBConfig; got {type(config).__name__}")
        damage: Damage = (
            ((_DamagedError,), "is damaged"),
            ((ArchiveError,), "is not a readable HJB solution file (damaged or not written by "
             "HJBSolution.save)"),
        )  # fmt: skip
        return cls._read(path, lambda archive: cls._from_archive(path, archive, config), damage)

    @classmethod
    def _from_archive(
        cls, path: Path, archive: NpzArchive, config: HJBConfig | None
    ) -> HJBSolution:
        """Validate the members of an archive, header first, and build the solution.

        ``_DamagedError`` / ``ArchiveError`` for a structural problem (the caller names the
        file), plain ``ValueError`` (naming it) for a version or config mismatch.
        """
        names = ("config_json", "meta_json", "checksum", *_ARRAYS)
        missing = [k for k in names if k not in archive.names]
        if missing:
            raise _DamagedError(f"missing member(s) {missing}; found {sorted(archive.names)}")
        texts = {k: archive.read_text(k) for k in ("config_json", "meta_json")}
        meta = _json_object(texts, "meta_json")
        stored = _json_object(texts, "config_json")
        checksum = archive.read_text("checksum", max_chars=64)
        if meta.get("format_version") != FORMAT_VERSION:
            raise ValueError(
                f"{path} has format version {meta.get('format_version')!r}; "
                f"this auv_gym reads version {FORMAT_VERSION} (solve again: "
                "auv_gym.hjb.load_or_solve replaces an older cache file)"
            )
        try:
            file_config = HJBConfig.from_dict(stored)
        except Exception as exc:  # any bad value in a damaged file
            raise _DamagedError(f"config_json is not a valid HJBConfig: {exc}") from None
        data = _read_arrays(archive, file_config)
        data.update({k: np.array(v) for k, v in texts.items()})
        if checksum != cls._checksum(data, archive.headers):
            raise _DamagedError("its checksum does not match its contents")
        for name, grid in (("r", r_grid(file_config)), ("phi", phi_grid(file_config))):
            if not np.allclose(data[name], grid, rtol=0.0, atol=1e-12):
                raise _DamagedError(f"{name} is not the grid of its config")
        _check_meta(meta)
        if config is not None and file_config != config:
            diff = {
                k: (stored.get(k, "<missing>"), v)
                for k, v in config.to_dict().items()
                if stored.get(k) != v
            }
            raise ValueError(
                f"{path} was solved for another config; differing fields (file, requested): {diff}"
            )
        try:
            return cls(
                config=file_config,
                r=data["r"],
                phi=data["phi"],
                value=data["value"],
                control=data["control"],
                method=meta["method"],
                iterations=meta["iterations"],
                residual=float(meta["residual"]),
                error_bound=float(meta["error_bound"]),
                wall_time=float(meta["wall_time"]),
                history=data["history"],
            )
        except (ValueError, OverflowError) as exc:
            raise _DamagedError(str(exc)) from None


class _DamagedError(Exception):
    """A structural problem in a solution file (turned into ``ValueError`` by ``load``)."""


#: Longest ``history`` read from a file (the default iteration limit of value iteration).
_MAX_HISTORY = 10_000_000


def _read_arrays(archive: NpzArchive, config: HJBConfig) -> dict[str, np.ndarray]:
    """The float members, each header checked against ``config``'s grid before reading."""
    table = (config.n_r + 1, config.n_phi)
    shapes: dict[str, tuple[int, ...] | None] = {
        "r": table[:1],
        "phi": table[1:],
        "value": table,
        "control": table,
        "history": None,
    }
    out: dict[str, np.ndarray] = {}
    for name, shape in shapes.items():
        head = archive.header(name)
        if head.dtype.kind != "f":
            raise _DamagedError(f"{name} is not a float array (dtype {head.dtype})")
        if shape is not None and head.shape != shape:
            raise _DamagedError(f"{name} must have shape {shape} for this config; got {head.shape}")
        if shape is None:
            out[name] = archive.read(name, ndim=1, max_size=_MAX_HISTORY)
        else:
            out[name] = archive.read(name, shape=shape)
    return out


def _check_meta(meta: dict[str, Any]) -> None:
    """Each metadata field present with its type (``bool`` is not a number here)."""
    kinds: dict[str, type | tuple[type, ...]] = {
        "method": str,
        "iterations": int,
        "residual": (int, float),
        "error_bound": (int, float),
        "wall_time": (int, float),
    }
    for key, kind in kinds.items():
        if key not in meta:
            raise _DamagedError(f"meta_json lacks the field {key!r}")
        if isinstance(meta[key], bool) or not isinstance(meta[key], kind):
            raise _DamagedError(f"meta_json field {key!r} has type {type(meta[key]).__name__}")


def _json_object(texts: dict[str, str], name: str) -> dict[str, Any]:
    """The JSON object held in the string member ``name`` of an archive."""
    try:
        obj = json.loads(texts[name])
    except (json.JSONDecodeError, RecursionError) as exc:
        raise _DamagedError(f"{name} is not valid JSON: {exc}") from None
    if not isinstance(obj, dict):
        raise _DamagedError(f"{name} is not a JSON object (got {type(obj).__name__})")
    return obj
