"""Stochastic HJB feedback for hitting the next waypoint (docs/MODEL.md §2; paper eq. 16–23).

    >>> from auv_gym.hjb import HJBConfig, solve_hjb
    >>> solution = solve_hjb(HJBConfig(n_r=20, n_phi=16), method="policy_iteration")
    >>> solution.value.shape
    (21, 16)

Modules, in import order (each imports only those before it):
:mod:`~auv_gym.hjb.config` (parameters and grid), :mod:`~auv_gym.hjb.chain`
(Kushner–Dupuis Markov chain, eq. 20–22), :mod:`~auv_gym.hjb.policy` (linear solves
under a fixed feedback: policy evaluation, hitting times), :mod:`~auv_gym.hjb.solution`
(tables, interpolation, save/load), :mod:`~auv_gym.hjb.solvers` (value iteration,
Gauss–Seidel, policy iteration) and :mod:`~auv_gym.hjb.cache` (solutions cached by
config: :func:`load_or_solve` is the cached entry, :func:`solve_hjb` always solves).
"""

from __future__ import annotations

from auv_gym.hjb.cache import default_cache_dir, load_or_solve
from auv_gym.hjb.config import HJBConfig
from auv_gym.hjb.policy import evaluate_policy, expected_exit_time
from auv_gym.hjb.solution import HJBSolution
from auv_gym.hjb.solvers import METHODS, solve_hjb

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
    "LegSolution": "auv_gym.hjb.world_solution",
    "solve_leg": "auv_gym.hjb.world",
    "world_transitions": "auv_gym.hjb.world_chain",
    "load_or_solve_leg": "auv_gym.hjb.world_cache",
    "leg_cache_path": "auv_gym.hjb.world_cache",
}
__all__ += sorted(_WORLD_EXPORTS)


def __getattr__(name: str) -> object:
    if name in _WORLD_EXPORTS:
        import importlib

        return getattr(importlib.import_module(_WORLD_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
