"""A planned mission, the annealing schedule and history, and the mission JSON format.

A mission file is the JSON object of :meth:`Mission.to_dict` plus ``"sha256"``, the SHA-256
of the other entries in canonical form (sorted keys, no spaces). :meth:`Mission.from_json`
refuses a damaged file with one ``ValueError`` naming it: invalid UTF-8 or JSON, not an
object, unknown or missing keys, wrong types, non-finite values, coordinates beyond
:data:`~auv_gym.config.MAX_COORDINATE`, or content that no longer matches its
``"sha256"`` (a file edited by hand on purpose loads again once that entry is deleted;
files without it load unchecked).
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
import os
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from auv_gym.config import MAX_COORDINATE
from auv_gym.files import read_bytes
from auv_gym.io import write_text_atomic
from auv_gym.planning.objective import PAPER_D_R, PAPER_V_R, FloatArray
from auv_gym.validation import as_real, check_int, check_range

#: Keys of a mission file: those of :meth:`Mission.to_dict` and the content digest.
MISSION_KEYS = (
    "waypoints",
    "total_reduction",
    "d_r",
    "v_r",
    "method",
    "seed",
    "field_name",
    "history",
    "info",
)
DIGEST_KEY = "sha256"


@dataclass(frozen=True)
class AnnealingSchedule:
    """Cooling schedule of Algorithm 1 (defaults: the paper's, Appendix A).

    - ``t0`` -- initial temperature (paper: 100), in units of ``R``.
    - ``cooling`` -- factor per level, ``tau <- cooling * tau`` (paper: 0.99), in (0, 1).
    - ``t_min`` -- stop when ``tau < t_min`` (paper: 1e-8).
    - ``max_attempts`` -- a level ends when ``n_attempts >= max_attempts`` (paper: 2000).
    - ``max_successes`` -- ... or when ``n_success >= max_successes`` (paper: 20).
    - ``step_std`` -- standard deviation of the move, degrees (paper: 0.01); the
      ``"adaptive"`` method starts from it and never goes below it.
    """

    t0: float = 100.0
    cooling: float = 0.99
    t_min: float = 1e-8
    max_attempts: int = 2000
    max_successes: int = 20
    step_std: float = 0.01

    def __post_init__(self) -> None:
        # Stored as the checked Python numbers (NumPy scalars in, plain JSON out).
        checked = {
            "t0": check_range("t0", self.t0, 0.0, None, lo_open=True),
            "cooling": check_range("cooling", self.cooling, 0.0, 1.0, lo_open=True, hi_open=True),
            "t_min": check_range("t_min", self.t_min, 0.0, self.t0, lo_open=True),
            "max_attempts": check_int("max_attempts", self.max_attempts, 2),
            "max_successes": check_int("max_successes", self.max_successes, 2),
            "step_std": check_range("step_std", self.step_std, 0.0, None, lo_open=True),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @classmethod
    def paper(cls) -> AnnealingSchedule:
        """The paper's schedule (Appendix A): 2292 levels from 100 to 1e-8."""
        return cls()

    @classmethod
    def short(cls) -> AnnealingSchedule:
        """A short schedule (``cooling = 0.9``: 219 levels, 500 attempts / 20 successes) for
        tests and quick looks; not the paper's."""
        return cls(cooling=0.9, max_attempts=500)

    @classmethod
    def adaptive(cls) -> AnnealingSchedule:
        """Default of the ``"adaptive"`` method: the paper's, cooled 3x faster
        (``cooling = 0.97``: 763 levels); adapted steps make up for the fewer levels."""
        return cls(cooling=0.97)

    @property
    def n_levels(self) -> int:
        """Number of temperatures ``tau_0 cooling^k >= t_min`` the loop runs at."""
        return int(math.floor(math.log(self.t_min / self.t0) / math.log(self.cooling) + 1e-12)) + 1


@dataclass(frozen=True)
class AnnealingHistory:
    """Per-level record of one chain: ``(L,)`` lists, one entry per temperature level.

    ``temperature`` of the level, ``energy`` (``-R_tot``) at its end, ``acceptance``
    (acceptances / attempts in the level), ``attempts`` and ``step_std`` used.
    """

    temperature: list[float]
    energy: list[float]
    acceptance: list[float]
    attempts: list[int]
    step_std: list[float]

    def __len__(self) -> int:
        return len(self.temperature)


@dataclass(frozen=True, eq=False)
class Mission:
    """A planned sequence of waypoints (what ``AUVWaypoint-v0`` runs).

    - ``waypoints`` -- ``(n, 2)`` (lon, lat), degrees, ``n >= 2``, finite and within
      ``|x| <= MAX_COORDINATE``; ``waypoints[0]`` is the start, ``waypoints[-1]`` the end.
    - ``total_reduction`` -- ``R_tot`` of eq. 1 on the field it was planned on (NaN: unknown).
    - ``d_r``, ``v_r`` -- the ``D_R`` and ``V_R`` used; ``method``, ``seed``, ``field_name``.
    - ``history`` -- the annealing record of the returned chain (``None`` for baselines).
    - ``info`` -- method-specific numbers (attempts, chains' values, timings).
    """

    waypoints: FloatArray
    total_reduction: float
    d_r: float = PAPER_D_R
    v_r: float = PAPER_V_R
    method: str = "paper"
    seed: int | None = None
    field_name: str = "custom"
    history: AnnealingHistory | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        wp = np.array(self.waypoints, dtype=np.float64)
        if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] < 2:
            raise ValueError(f"waypoints must have shape (n >= 2, 2); got {wp.shape}")
        if not np.all(np.isfinite(wp)):
            raise ValueError("waypoints must be finite")
        if np.any(np.abs(wp) > MAX_COORDINATE):
            raise ValueError(
                f"waypoints must lie within |x| <= {MAX_COORDINATE:g} map units; "
                f"got max |x| = {float(np.max(np.abs(wp))):.6g}"
            )
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints", wp)
        for name in ("d_r", "v_r", "total_reduction"):  # NumPy scalars in, plain JSON out
            object.__setattr__(self, name, as_real(name, getattr(self, name)))

    @property
    def n(self) -> int:
        """Number of waypoints, start and end included."""
        return int(self.waypoints.shape[0])

    @property
    def start(self) -> FloatArray:
        return self.waypoints[0]

    @property
    def end(self) -> FloatArray:
        return self.waypoints[-1]

    def to_dict(self) -> dict[str, Any]:
        return {
            "waypoints": self.waypoints.tolist(),
            "total_reduction": self.total_reduction,
            "d_r": self.d_r,
            "v_r": self.v_r,
            "method": self.method,
            "seed": self.seed,
            "field_name": self.field_name,
            "history": None if self.history is None else asdict(self.history),
            "info": self.info,
        }

    @classmethod
    def from_dict(cls, data: Any) -> Mission:
        """Inverse of :meth:`to_dict`; every entry but ``waypoints`` is optional.

        Raises ``ValueError`` naming the entry for unknown keys, wrong types, non-finite
        numbers, out-of-range values, or a ``"sha256"`` that does not match the content.
        """
        if not isinstance(data, dict):
            raise ValueError(f"mission data must be a JSON object; got {type(data).__name__}")
        unknown = sorted(str(k) for k in data if k not in (*MISSION_KEYS, DIGEST_KEY))
        if unknown:
            raise ValueError(f"unknown mission keys {unknown}; allowed: {list(MISSION_KEYS)}")
        if "waypoints" not in data:
            raise ValueError("mission data must contain 'waypoints'")
        if DIGEST_KEY in data:
            _check_digest(data)
        seed = data.get("seed")
        return cls(
            waypoints=_point_array(data["waypoints"]),
            total_reduction=_real("total_reduction", data.get("total_reduction", math.nan)),
            d_r=check_range("d_r", data.get("d_r", PAPER_D_R), 0.0, MAX_COORDINATE),
            v_r=check_range("v_r", data.get("v_r", PAPER_V_R), 0.0, MAX_COORDINATE, lo_open=True),
            method=_text("method", data.get("method", "unknown")),
            seed=None if seed is None else check_int("seed", seed, 0),
            field_name=_text("field_name", data.get("field_name", "custom")),
            history=_history(data.get("history")),
            info=_info(data.get("info")),
        )

    def to_json(self, path: str | os.PathLike[str]) -> None:
        """Write the mission as JSON with its ``"sha256"``, atomically (floats round-trip)."""
        data = self.to_dict()
        write_text_atomic(path, json.dumps({**data, DIGEST_KEY: _digest(data)}))

    @classmethod
    def from_json(cls, path: str | os.PathLike[str]) -> Mission:
        """Load a mission file; a damaged one raises one ``ValueError`` naming ``path``.

        A missing or unreadable file raises the ``OSError`` of ``open``; a folder
        ``IsADirectoryError``; a FIFO, device or socket a ``ValueError`` (never read).
        """
        raw = read_bytes(path)
        try:
            return cls.from_dict(json.loads(raw.decode("utf-8")))
        except (ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError too
            raise ValueError(f"{os.fspath(path)}: not a valid mission file: {exc}") from None


# ------------------------------------------------------------------ JSON field checks
def _digest(data: dict[str, Any]) -> str:
    """SHA-256 of ``data`` as JSON, canonical (after a JSON round trip, sorted, compact)."""
    canonical = json.dumps(json.loads(json.dumps(data)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def _check_digest(data: dict[str, Any]) -> None:
    content = {k: v for k, v in data.items() if k != DIGEST_KEY}
    if data[DIGEST_KEY] != _digest(content):
        raise ValueError(
            f"content does not match its {DIGEST_KEY!r} entry: the file changed after it was "
            f"written (if it was edited on purpose, delete the {DIGEST_KEY!r} entry)"
        )


def _is_number(x: Any) -> bool:
    """A real number (not a bool) that converts to a finite float."""
    if not isinstance(x, numbers.Real) or isinstance(x, (bool, np.bool_)):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:  # an integer beyond the float range
        return False


def _real(name: str, x: Any) -> float:
    """A finite real number or NaN (``+-inf``, huge integers and non-numbers refused)."""
    if not (_is_number(x) or (isinstance(x, float) and math.isnan(x))):
        raise ValueError(f"{name} must be a finite number or NaN; got {x!r:.80}")
    return float(x)


def _text(name: str, x: Any) -> str:
    if not isinstance(x, str):
        raise ValueError(f"{name} must be a string; got {type(x).__name__}")
    return x


def _point_array(x: Any) -> FloatArray:
    """``waypoints``: a list of ``[lon, lat]`` number pairs (bools and strings refused)."""
    if not isinstance(x, list) or not all(
        isinstance(p, list) and len(p) == 2 and all(_is_number(c) for c in p) for p in x
    ):
        raise ValueError("waypoints must be a list of [lon, lat] pairs of finite numbers")
    return np.array(x, dtype=np.float64).reshape(-1, 2)


def _number_list(name: str, x: Any, integer: bool = False) -> list[Any]:
    if not isinstance(x, list) or not all(
        _is_number(v) and (not integer or isinstance(v, numbers.Integral)) for v in x
    ):
        what = "integers" if integer else "finite numbers"
        raise ValueError(f"history.{name} must be a list of {what}")
    return [int(v) for v in x] if integer else [float(v) for v in x]


def _history(x: Any) -> AnnealingHistory | None:
    if x is None:
        return None
    names = [f.name for f in fields(AnnealingHistory)]
    if not isinstance(x, dict) or sorted(x) != sorted(names):
        raise ValueError(f"history must be null or an object with exactly the keys {names}")
    lists = {k: _number_list(k, x[k], integer=(k == "attempts")) for k in names}
    if len({len(v) for v in lists.values()}) > 1:
        raise ValueError(
            f"history lists must have equal lengths; got {[len(v) for v in lists.values()]}"
        )
    return AnnealingHistory(**lists)


def _info(x: Any) -> dict[str, Any]:
    if x is None:
        return {}
    if not isinstance(x, dict):
        raise ValueError(f"info must be null or a JSON object; got {type(x).__name__}")
    return dict(x)
