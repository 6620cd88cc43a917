"""Stochastic HJB feedback for hitting the next waypoint (docs/MODEL.md §2; paper eq. 16–23).

    >>> from auv_gym.hjb import HJBConfig, solve_hjb
    >>> solution = solve_hjb(HJBConfig(n_r=20, n_phi=16), method="policy_iteration")
    >>> solution.value.shape
    (21, 16)

Two systems share the generic pieces at this level (:mod:`~auv_gym.hjb.bounds`, a
posteriori error bounds; :mod:`~auv_gym.hjb.archive`, the solution files' frame;
:mod:`~auv_gym.hjb.montecarlo`, the batched episodes):
:mod:`auv_gym.hjb.relative`, the paper's relative ``(r, phi)`` problem (config -> chain ->
policy -> solution -> solvers -> cache, and its Monte Carlo in ``simulate``), and
:mod:`auv_gym.hjb.world`, the world-frame leg in a known current (kernels -> chain ->
solution -> solver -> cache, and ``rollout``), built on the relative one.
:func:`load_or_solve` is the cached entry, :func:`solve_hjb` always solves.
"""

from __future__ import annotations

import importlib

from auv_gym.hjb.relative.cache import default_cache_dir, load_or_solve
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.relative.policy import evaluate_policy, expected_exit_time
from auv_gym.hjb.relative.solution import HJBSolution
from auv_gym.hjb.relative.solvers import METHODS, solve_hjb

__all__ = [
    "METHODS",
    "HJBConfig",
    "HJBSolution",
    "default_cache_dir",
    "evaluate_policy",
    "expected_exit_time",
    "load_or_solve",
    "solve_hjb",
]

#: The world-frame (current-aware) leg solver, docs/MODEL.md §5: imported on first use,
#: so that ``import auv_gym.hjb`` does not load numba.
_WORLD_EXPORTS = {
    "LegSolution": "auv_gym.hjb.world.solution",
    "solve_leg": "auv_gym.hjb.world.solver",
    "world_transitions": "auv_gym.hjb.world.chain",
    "load_or_solve_leg": "auv_gym.hjb.world.cache",
    "leg_cache_path": "auv_gym.hjb.world.cache",
}
__all__ += sorted(_WORLD_EXPORTS)


def __getattr__(name: str) -> object:
    if name in _WORLD_EXPORTS:
        return getattr(importlib.import_module(_WORLD_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
