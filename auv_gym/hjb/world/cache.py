"""World-frame legs cached on disk by (config, leg, current identity, resolution).

The folder is :func:`auv_gym.hjb.relative.cache.default_cache_dir` (``$AUV_GYM_CACHE/hjb`` or
``~/.cache/auv_gym/hjb``), files ``leg-<hash>.npz`` written atomically. A file that
cannot be used -- damaged, or a valid leg of another request (config, start, target,
current key or resolution: a file copied or renamed into place) -- is reported in one line
on stderr and replaced by a fresh solve.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from auv_gym.hjb.relative.cache import default_cache_dir
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.world.chain import CurrentFn, check_point, check_resolution
from auv_gym.hjb.world.solution import LEG_FORMAT_VERSION, LegSolution
from auv_gym.hjb.world.solver import (
    DEFAULT_N_THETA,
    DEFAULT_TOL,
    WORLD_SOLVER_REVISION,
    default_h,
    default_handover,
    default_margin,
    solve_leg,
)
from auv_gym.validation import check_range


def leg_cache_path(
    config: HJBConfig,
    start: Any,
    target: Any,
    current_key: str,
    *,
    margin: float | None = None,
    h: float | None = None,
    n_theta: int = DEFAULT_N_THETA,
    tol: float = DEFAULT_TOL,
    handover: float | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
) -> Path:
    """The cache file of a leg: a hash of config, leg, current key, resolution (``None``
    margin and handover resolved to their defaults first) and tol."""
    margin = default_margin(config) if margin is None else margin
    handover = default_handover(config) if handover is None else handover
    h = default_h(config) if h is None else h

    key = json.dumps(
        {
            "config": config.to_dict(),
            "start": [float(c) for c in check_point("start", start)],
            "target": [float(c) for c in check_point("target", target)],
            "current": str(current_key),
            "margin": float(margin),
            "h": float(h),
            "n_theta": int(n_theta),
            "tol": float(tol),
            "handover": float(handover),
            "format": LEG_FORMAT_VERSION,
            "revision": WORLD_SOLVER_REVISION,
        },
        sort_keys=True,
    )
    digest = hashlib.sha256(key.encode()).hexdigest()[:24]
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return folder / f"leg-{digest}.npz"


def load_or_solve_leg(
    config: HJBConfig,
    start: Any,
    target: Any,
    current: CurrentFn | None = None,
    *,
    current_key: str | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    margin: float | None = None,
    h: float | None = None,
    n_theta: int = DEFAULT_N_THETA,
    tol: float = DEFAULT_TOL,
    handover: float | None = None,
    progress: bool | Callable[[str], None] = False,
) -> LegSolution:
    """The cached leg if a valid file exists for the same inputs, else solve and store it.

    A callable cannot be hashed, so with a ``current`` the caller must pass
    ``current_key``, a string that identifies the field (e.g.
    ``"bank:<hash>:placement:<i,sx,sy,sym>"``); without one the key is ``"none"``. The
    folder is :func:`auv_gym.hjb.default_cache_dir` (``$AUV_GYM_CACHE/hjb``); files are
    written atomically. A cached file is used only if it holds this very leg (config,
    start, target, current key, margin, ``h``, ``n_theta``, tol, handover); a damaged
    file, or one of another leg, is reported in one line on stderr and replaced.
    """
    if current is None:
        if current_key not in (None, "none"):
            raise ValueError(
                f"current_key must be None or 'none' without a current; got {current_key!r}"
            )
        current_key = "none"
    elif not isinstance(current_key, str) or not current_key or current_key == "none":
        raise ValueError(
            "current_key must be a non-empty string identifying the current field (not 'none')"
        )
    res = _resolution(config, margin, h, n_theta, tol, handover)
    path = leg_cache_path(config, start, target, current_key, cache_dir=cache_dir, **res)
    cached = _cached(path, _request(config, start, target, current_key, res))
    if cached is not None:
        return cached
    solution = solve_leg(
        config, start, target, current, current_key=current_key, progress=progress, **res
    )
    try:
        solution.save(path)
    except OSError as exc:
        print(f"auv_gym.hjb: could not cache the leg at {path}: {exc}", file=sys.stderr)
    return solution


def _resolution(
    config: HJBConfig, margin: Any, h: Any, n_theta: Any, tol: Any, handover: Any
) -> dict[str, Any]:
    """The resolution of a leg, checked and coerced (defaults resolved) before the cache
    path is hashed from it: ``int(8.5)`` must not find the file of ``n_theta = 8``."""
    if not isinstance(config, HJBConfig):
        raise TypeError(f"config must be an HJBConfig; got {type(config).__name__}")
    margin, h, n_theta, handover = check_resolution(
        config,
        default_margin(config) if margin is None else margin,
        default_h(config) if h is None else h,
        n_theta,
        default_handover(config) if handover is None else handover,
    )
    tol = check_range("tol", tol, 0.0, None, lo_open=True)
    return {"margin": margin, "h": h, "n_theta": n_theta, "tol": tol, "handover": handover}


def _cached(path: Path, wanted: dict[str, Any]) -> LegSolution | None:
    """The leg in ``path`` if it is the ``wanted`` one (:func:`_request`); ``None`` if there
    is no file, or (said in one line on stderr) a damaged one or one of another leg."""
    try:
        cached = LegSolution.load(path)
    except FileNotFoundError:
        return None
    except ValueError as exc:
        print(f"auv_gym.hjb: ignoring cached {path}: {exc}", file=sys.stderr)
        return None
    diff = {k: (got, wanted[k]) for k, got in _identity(cached).items() if got != wanted[k]}
    if not diff:
        return cached
    print(
        f"auv_gym.hjb: ignoring cached {path}: it holds another leg; differing fields "
        f"(file, requested): {diff}",
        file=sys.stderr,
    )
    return None


def _identity(leg: LegSolution) -> dict[str, Any]:
    """What a leg was solved for, in the terms of :func:`_request`."""
    handover = leg.config.delta if leg.handover is None else leg.handover
    return {
        "config": leg.config.to_dict(),
        "start": [float(c) for c in leg.start],
        "target": [float(c) for c in leg.target],
        "current_key": leg.current_key,
        "margin": float(leg.margin),
        "h": float(leg.h),
        "n_theta": int(leg.n_theta),
        "tol": float(leg.tol),
        "handover": float(handover),
    }


def _request(
    config: HJBConfig, start: Any, target: Any, current_key: str, res: dict[str, Any]
) -> dict[str, Any]:
    """The inputs of a :func:`load_or_solve_leg` call, defaults resolved as the solver does."""
    margin, h, handover = res["margin"], res["h"], res["handover"]
    return {
        "config": config.to_dict(),
        "start": [float(c) for c in check_point("start", start)],
        "target": [float(c) for c in check_point("target", target)],
        "current_key": current_key,
        "margin": float(default_margin(config) if margin is None else margin),
        "h": float(default_h(config) if h is None else h),
        "n_theta": int(res["n_theta"]),
        "tol": float(res["tol"]),
        "handover": float(default_handover(config) if handover is None else handover),
    }
