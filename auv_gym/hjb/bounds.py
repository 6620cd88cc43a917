"""A posteriori error bounds of an absorbing Markov chain's value table, shared by the
relative (:mod:`auv_gym.hjb.relative`) and world-frame (:mod:`auv_gym.hjb.world`) solvers."""

from __future__ import annotations

import math

import numpy as np


def residual_excess(value: np.ndarray, rho_plus: float, c_min: float) -> np.ndarray:
    """Pointwise bound on ``J_mu - V`` for a policy ``mu`` with ``T_mu V - V <= rho_plus``.

    For a chain with per-step cost at least ``c_min > 0`` and absorbing values ``>= 0``,
    and a table ``V >= 0`` (the free nodes, any shape): ``E_x[N] <= V(x) / (c_min -
    rho_plus)`` steps to absorption under ``mu`` (``V(x) + rho_plus E[N ^ n] >= E[cost of
    n steps + V(x_n)] >= c_min E[N ^ n]``), so ``mu`` is proper and ``J_mu - V <= rho_plus
    E[N] <= rho_plus V / (c_min - rho_plus)``. Infinite where that cannot be concluded
    (``rho_plus >= c_min`` or ``V < 0`` somewhere).
    """
    value = np.asarray(value, dtype=np.float64)
    if not (rho_plus < c_min and np.all(value >= 0.0)):
        return np.full(value.shape, np.inf)
    return max(rho_plus, 0.0) * value / (c_min - rho_plus)


def sup_error_bound(value: np.ndarray, upper: np.ndarray, rho_minus: float, c_min: float) -> float:
    """Bound on ``max |V - V*|`` over the free nodes (tables of one shape).

    ``upper >= V* - V`` pointwise (e.g. ``J_mu - V`` bounded by :func:`residual_excess`,
    as ``V* <= J_mu`` for every policy); ``rho_minus >= max(V - T V)`` with ``T`` the
    Bellman operator (the minimum over the controls). With an (epsilon-)optimal policy
    ``mu*``: ``V - V* <= rho_minus E[N_mu*]`` and ``c_min E[N_mu*] <= V* <= V + upper``,
    so ``V - V* <= rho_minus (V + upper) / c_min``. Returns the larger side's maximum
    (``inf`` if either is not finite).
    """
    upper = np.asarray(upper, dtype=np.float64)
    if not (np.all(np.isfinite(upper)) and math.isfinite(rho_minus)):
        return math.inf
    lower = max(rho_minus, 0.0) * (np.asarray(value) + np.maximum(upper, 0.0)) / c_min
    out = max(float(np.max(upper, initial=0.0)), float(np.max(lower, initial=0.0)))
    return out if math.isfinite(out) else math.inf
