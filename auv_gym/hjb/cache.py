"""Solutions cached on disk, keyed by config, so agents do not re-solve on every run.

The cache folder is ``$AUV_GYM_CACHE/hjb`` if that variable is set, else
``~/.cache/auv_gym/hjb``. A file's name is a hash of the config's canonical JSON, the
file format version and the solver revision; files are written atomically, and a damaged
or mismatching file is replaced by a fresh solve.
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Callable
from pathlib import Path

from auv_gym.hjb.config import HJBConfig
from auv_gym.hjb.solution import FORMAT_VERSION, HJBSolution
from auv_gym.hjb.solvers import solve_hjb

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
    version) is reported in one line on stderr and replaced by a fresh solve.
    """
    path = cache_path(config, cache_dir)
    if path.is_file():
        try:
            return HJBSolution.load(path, config=config)
        except FileNotFoundError:  # removed meanwhile by another process: solve
            pass
        except ValueError as exc:  # damaged (any kind), another version or config
            print(f"auv_gym.hjb: re-solving over the cached file: {exc}", file=sys.stderr)
    solution = solve_hjb(config, method=method, progress=progress)
    try:
        solution.save(path)
    except OSError as exc:  # a read-only or full cache must not lose the solve
        print(f"auv_gym.hjb: could not cache the solution at {path}: {exc}", file=sys.stderr)
    return solution
