"""Solutions cached on disk, keyed by config, so agents do not re-solve on every run.

The cache folder is ``$AUV_GYM_CACHE/hjb`` if that variable is set, else
``~/.cache/auv_gym/hjb``. A file's name is a hash of the config's canonical JSON, the
file format version and the solver revision; files are written atomically. A file that
cannot be used -- damaged, another format version, made for another config, or not a
solver's output for it (a table saved with another method name, or whose recorded residual
or control table its value table contradicts: a file edited, copied or renamed into place)
-- is reported in one line on stderr and replaced by a fresh solve.
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from auv_gym.hjb.relative.chain import control_set, control_split
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.relative.solution import FORMAT_VERSION, HJBSolution
from auv_gym.hjb.relative.solvers import METHODS, bellman_candidates, solve_hjb

#: Part of the cache key: bump whenever the solver's output can change for the same config
#: (e.g. how exact ties between controls are broken), so stale files are not reused.
SOLVER_REVISION = 2


def default_cache_dir() -> Path:
    """``$AUV_GYM_CACHE/hjb`` or ``~/.cache/auv_gym/hjb``."""
    root = os.environ.get("AUV_GYM_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "auv_gym"
    return base / "hjb"


def cache_path(config: HJBConfig, cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """The file that holds (or will hold) ``config``'s solution."""
    tag = f"{config.to_json()}|v{FORMAT_VERSION}|s{SOLVER_REVISION}"
    key = hashlib.sha256(tag.encode()).hexdigest()[:20]
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return folder / f"hjb-{key}.npz"


def load_or_solve(
    config: HJBConfig,
    method: str = "policy_iteration",
    cache_dir: str | os.PathLike[str] | None = None,
    progress: bool | Callable[[str], None] = False,
) -> HJBSolution:
    """The cached solution of ``config`` if there is a valid one, else solve and store it.

    Every method reaches the same fixed point, so a cached solution is reused whichever
    method made it. A cache file that cannot be used (damaged in any way, another format
    version or config, or not a solution of ``config``: :func:`not_a_solution`) is
    reported in one line on stderr and replaced by a fresh solve.
    """
    path = cache_path(config, cache_dir)
    try:
        cached = HJBSolution.load(path, config=config)
        problem = not_a_solution(cached)
        if problem is None:
            return cached
        print(f"auv_gym.hjb: re-solving over the cached file {path}: {problem}", file=sys.stderr)
    except FileNotFoundError:  # none yet (or removed meanwhile by another process): solve
        pass
    except ValueError as exc:  # damaged (any kind), another version or config, unreadable
        print(f"auv_gym.hjb: re-solving over the cached file: {exc}", file=sys.stderr)
    solution = solve_hjb(config, method=method, progress=progress)
    try:
        solution.save(path)
    except OSError as exc:  # a read-only or full cache must not lose the solve
        print(f"auv_gym.hjb: could not cache the solution at {path}: {exc}", file=sys.stderr)
    return solution


#: Round-off allowed between a file's recorded residual, or its control's Bellman value,
#: and the ones recomputed from its value table (relative to ``max(1, max |V|)``).
CHECK_RTOL = 1e-9


def not_a_solution(solution: HJBSolution) -> str | None:
    """Why ``solution`` is not the solver's output for its config, or ``None``.

    It must name one of the solver's methods and record an error bound, its value table
    must have the Bellman residual it records, and its control table must hold controls
    of the control set that minimise eq. 20 given its value (to :data:`CHECK_RTOL`). One
    Bellman evaluation.
    """
    if solution.method not in METHODS:
        return f"method {solution.method!r} is not one of the solver's {METHODS}"
    if not solution.error_bound >= 0.0:
        return f"it records no error bound (error_bound {solution.error_bound})"
    cfg = solution.config
    cand = bellman_candidates(control_split(cfg), np.asarray(solution.value))
    best = cand.min(axis=0)
    scale = CHECK_RTOL * max(1.0, float(np.max(np.abs(solution.value))))
    residual = float(np.max(np.abs(best - solution.value[1:-1])))
    if not abs(residual - solution.residual) <= scale:
        return (
            f"its value table has residual {residual:.3e}, not the {solution.residual:.3e} recorded"
        )
    u_set = control_set(cfg)
    ctl = solution.control[1:-1]
    idx = np.clip(np.rint((ctl + 1.0) * (u_set.size - 1) / 2.0).astype(np.int64), 0, u_set.size - 1)
    if not np.array_equal(u_set[idx], ctl):
        return "its control table holds controls outside the control set"
    chosen = np.take_along_axis(cand, idx[None], axis=0)[0]
    if not np.all(chosen - best <= scale):
        return "its control table is not the minimiser of eq. 20 given its value table"
    return None
