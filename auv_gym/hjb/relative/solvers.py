"""Solvers for the discrete HJB equation (eq. 20): value iteration (the paper's Jacobi
sweeps), red–black Gauss–Seidel and Howard's policy iteration, all to the same fixed point
of the chain (:mod:`auv_gym.hjb.relative.chain`), with a proven error bound. The methods
and their stopping rules: docs/MODEL.md §7.3. :func:`solve_hjb` always solves;
:func:`auv_gym.hjb.relative.cache.load_or_solve` is the cached entry.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Literal

import numpy as np

from auv_gym.hjb.relative.chain import (
    ControlSplit,
    control_set,
    control_split,
    pad_rows,
    phi_grid,
    policy_system,
    r_grid,
)
from auv_gym.hjb.relative.config import HJBConfig
from auv_gym.hjb.relative.policy import PolicyEvaluator, residual_error_bound, value_error_bound
from auv_gym.hjb.relative.solution import HJBSolution

__all__ = [
    "COARSE_START_NODES",
    "IMPROVEMENT_TOL",
    "MAX_INEXACT_IN_A_ROW",
    "METHODS",
    "Method",
    "bellman_candidates",
    "bellman_residual",
    "greedy_control_index",
    "solve_hjb",
]

Method = Literal["value_iteration", "gauss_seidel", "policy_iteration"]
METHODS: tuple[str, ...] = ("value_iteration", "gauss_seidel", "policy_iteration")

#: Interior-node count above which policy iteration starts from a coarser grid's policy.
COARSE_START_NODES = 40_000

#: Policy iteration keeps a node's control unless another is better by more than this
#: (relative to ``max(1, |V|)``): round-off must not make it cycle between tied controls.
IMPROVEMENT_TOL = 1e-12

#: At most this many approximate evaluations in a row before an exact one.
MAX_INEXACT_IN_A_ROW = 4


ProgressFn = Callable[[str], None]


def _printer(progress: bool | ProgressFn) -> ProgressFn | None:
    if callable(progress):
        return progress
    if progress:
        return lambda line: print(line, file=sys.stderr, flush=True)
    return None


# -- Bellman operator -------------------------------------------------------------------------
def _neighbours(full: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``V`` at ``r + h_r``, ``r - h_r``, ``phi + h``, ``phi - h`` of every interior node."""
    centre = full[1:-1]
    return full[2:], full[:-2], np.roll(centre, -1, axis=1), np.roll(centre, 1, axis=1)


def bellman_candidates(split: ControlSplit, full: np.ndarray) -> np.ndarray:
    """``(n_controls, n_r - 1, n_phi)``: right-hand side of eq. 20 for every control."""
    v_rp, v_rm, v_pp, v_pm = _neighbours(full)
    base = split.w_r_plus * v_rp + split.w_r_minus * v_rm + split.d_phi * (v_pp + v_pm)
    cand = split.c_plus * v_pp
    cand += split.c_minus * v_pm
    cand += base
    cand += split.cost
    cand *= split.inv_q
    return cand


def bellman_residual(config: HJBConfig, value: np.ndarray) -> float:
    """``max |min_u T_u V - V|`` over the interior nodes, for an ``(n_r + 1, n_phi)`` table."""
    split = control_split(config)
    return float(np.max(np.abs(bellman_candidates(split, value).min(axis=0) - value[1:-1])))


def greedy_control_index(
    config: HJBConfig, value: np.ndarray, split: ControlSplit | None = None
) -> np.ndarray:
    """``(n_r + 1, n_phi)`` index into the control set of the minimiser of eq. 20 given ``V``.

    Eq. 20 holds only at interior nodes; the absorbing rows ``r = delta`` and ``r = r_max``
    copy the control of their neighbouring interior row, so that the table interpolates to
    a usable feedback all the way to the boundary.
    """
    split = control_split(config) if split is None else split
    idx = np.empty((config.n_r + 1, config.n_phi), dtype=np.int64)
    idx[1:-1] = np.argmin(bellman_candidates(split, value), axis=0)
    idx[0] = idx[1]
    idx[-1] = idx[-2]
    return idx


# -- value iteration --------------------------------------------------------------------------
def _value_iteration_loop(
    config: HJBConfig,
    sweep: Callable[[np.ndarray], float],
    full: np.ndarray,
    max_iterations: int,
    report: ProgressFn | None,
    name: str,
) -> tuple[int, list[float]]:
    history: list[float] = []
    t0 = time.perf_counter()
    last = t0
    for it in range(1, max_iterations + 1):
        change = sweep(full)
        history.append(change)
        now = time.perf_counter()
        if report is not None and (now - last > 2.0 or change < config.tol):
            report(f"{name}: iteration {it}, change {change:.3e}, {now - t0:.1f} s")
            last = now
        if change < config.tol:
            return it, history
    raise RuntimeError(
        f"{name} did not reach tol={config.tol:g} in {max_iterations} iterations "
        f"(last change {history[-1]:.3e})"
    )


def _jacobi_sweep(split: ControlSplit) -> Callable[[np.ndarray], float]:
    def sweep(full: np.ndarray) -> float:
        new = bellman_candidates(split, full).min(axis=0)
        change = float(np.max(np.abs(new - full[1:-1])))
        full[1:-1] = new
        return change

    return sweep


def _red_black_sweep(config: HJBConfig, split: ControlSplit) -> Callable[[np.ndarray], float]:
    n_int, n_phi = config.n_r - 1, config.n_phi
    rows = np.arange(n_int)[:, None]
    colours = []
    for colour in (0, 1):
        j = 2 * np.arange(n_phi // 2)[None, :] + (rows + colour) % 2  # (n_int, n_phi/2)
        coeffs = tuple(
            np.take_along_axis(a, j if a.ndim == 2 else j[None], axis=-1)
            for a in (split.w_r_plus, split.w_r_minus, split.d_phi)
        )
        k_coeffs = tuple(
            np.take_along_axis(a, np.broadcast_to(j, (a.shape[0], *j.shape)), axis=-1)
            for a in (split.c_plus, split.c_minus, split.inv_q)
        )
        colours.append((j, (j + 1) % n_phi, (j - 1) % n_phi, coeffs, k_coeffs))

    def sweep(full: np.ndarray) -> float:
        change = 0.0
        for j, jp, jm, (w_rp, w_rm, d_p), (c_p, c_m, inv_q) in colours:
            i = rows + 1
            v_pp = full[i, jp]
            v_pm = full[i, jm]
            base = w_rp * full[i + 1, j] + w_rm * full[i - 1, j] + d_p * (v_pp + v_pm)
            cand = c_p * v_pp
            cand += c_m * v_pm
            cand += base
            cand += split.cost
            cand *= inv_q
            new = cand.min(axis=0)
            change = max(change, float(np.max(np.abs(new - full[i, j]))))
            full[i, j] = new
        return change

    return sweep


def _initial_value(config: HJBConfig) -> np.ndarray:
    """``V = 0`` inside, eq. 23 on the boundary (the paper's start; V_n increases to V*)."""
    return pad_rows(config, np.zeros((config.n_r - 1, config.n_phi)))


# -- policy iteration -------------------------------------------------------------------------
def _coarse(config: HJBConfig) -> HJBConfig:
    return config.replace(n_r=max(2, config.n_r // 2), n_phi=max(4, 2 * (config.n_phi // 4)))


def _interpolate_value(fine: HJBConfig, coarse: HJBSolution) -> np.ndarray:
    r, phi = np.meshgrid(r_grid(fine), phi_grid(fine), indexing="ij")
    return pad_rows(fine, coarse.value_at(r, phi)[1:-1])


def _initial_guess(config: HJBConfig, report: ProgressFn | None, max_iterations: int) -> np.ndarray:
    """The ``V`` whose greedy policy starts policy iteration.

    On grids above :data:`COARSE_START_NODES`: the solution of a twice coarser grid
    (solved the same way), interpolated. Otherwise straight-line time plus turning time,
    ``(r - delta) / v + rho_min |phi|``, whose greedy policy points at the target (proper).
    """
    if (config.n_r - 1) * config.n_phi > COARSE_START_NODES:
        coarse_cfg = _coarse(config)
        if report is not None:
            report(f"policy_iteration: start from {coarse_cfg.n_r}x{coarse_cfg.n_phi} grid")
        v_c = _policy_iteration(coarse_cfg, report, max_iterations)[0]
        coarse_sol = HJBSolution.from_tables(
            coarse_cfg, v_c, np.zeros_like(v_c), method="policy_iteration"
        )
        return _interpolate_value(config, coarse_sol)
    r = r_grid(config)[:, None]
    phi = phi_grid(config)[None, :]
    return pad_rows(config, ((r - config.delta) / config.v + config.rho_min * np.abs(phi))[1:-1])


def _improvement(
    split: ControlSplit, value: np.ndarray, policy: np.ndarray
) -> tuple[np.ndarray, np.ndarray, tuple[float, float, float]]:
    """``(improve, greedy, (residual, rho_plus, rho_minus))``: nodes whose control another
    beats by more than :data:`IMPROVEMENT_TOL`, the greedy control index, the Bellman
    residual of ``V``, ``max (T_policy V - V)`` and ``max (V - T V)``."""
    cand = bellman_candidates(split, value)
    best = cand.min(axis=0)
    current = np.take_along_axis(cand, policy[None], axis=0)[0]
    improve = current - best > IMPROVEMENT_TOL * np.maximum(1.0, np.abs(best))
    gap = best - value[1:-1]
    rho_plus = float(np.max(current - value[1:-1]))
    residuals = (float(np.max(np.abs(gap))), rho_plus, float(np.max(-gap)))
    return improve, np.argmin(cand, axis=0), residuals


def _policy_iteration(
    config: HJBConfig,
    report: ProgressFn | None,
    max_iterations: int,
    split: ControlSplit | None = None,
) -> tuple[np.ndarray, np.ndarray, int, list[float], tuple[float, float, float]]:
    """Howard's policy iteration; returns ``(V, policy index, iterations, history,
    (residual, rho_plus, rho_minus))`` (see :func:`_improvement`)."""
    split = control_split(config) if split is None else split
    u_set = control_set(config)
    large = (config.n_r - 1) * config.n_phi > COARSE_START_NODES
    policy = np.argmin(bellman_candidates(split, _initial_guess(config, report, max_iterations)), 0)
    history: list[float] = []
    evaluator = PolicyEvaluator((config.n_r - 1, config.n_phi))
    changed, value, inexact_in_a_row, want_exact = 1.0, None, 0, True
    t0 = time.perf_counter()
    for it in range(1, max_iterations + 1):
        a, rhs = policy_system(config, u_set[policy])
        x0 = None if value is None else value[1:-1].ravel()
        exact_request = not large or want_exact or inexact_in_a_row >= MAX_INEXACT_IN_A_ROW
        x, exact = evaluator.solve(a, rhs, x0, changed, exact=exact_request)
        inexact_in_a_row = 0 if exact else inexact_in_a_row + 1
        value = pad_rows(config, x.reshape(policy.shape))
        improve, greedy, residuals = _improvement(split, value, policy)
        residual = residuals[0]
        n_changed = int(np.count_nonzero(improve))
        history.append(residual)
        if report is not None:
            report(
                f"policy_iteration {config.n_r}x{config.n_phi}: iteration {it}, "
                f"{'exact' if exact else 'approximate'} evaluation, "
                f"{n_changed} controls changed, Bellman residual {residual:.3e}, "
                f"{evaluator.factorizations} LU, {time.perf_counter() - t0:.1f} s"
            )
        if n_changed == 0 and exact:
            return value, policy, it, history, residuals
        # A policy stable on an approximate value is checked by an exact evaluation.
        want_exact = n_changed == 0
        policy = np.where(improve, greedy, policy)
        changed = n_changed / policy.size
    raise RuntimeError(f"policy iteration did not converge in {max_iterations} iterations")


def _value_iteration(
    config: HJBConfig,
    method: str,
    split: ControlSplit,
    report: ProgressFn | None,
    max_iterations: int,
) -> tuple[np.ndarray, np.ndarray, int, list[float], float]:
    """Jacobi or red-black sweeps from :func:`_initial_value`; returns ``(V, control index,
    sweeps, history, residual)``."""
    value = _initial_value(config)
    sweep = _jacobi_sweep(split) if method == "value_iteration" else _red_black_sweep(config, split)
    iterations, history = _value_iteration_loop(
        config, sweep, value, max_iterations, report, method
    )
    index = greedy_control_index(config, value, split)
    residual = float(np.max(np.abs(bellman_candidates(split, value).min(axis=0) - value[1:-1])))
    return value, index, iterations, history, residual


# -- entry point ------------------------------------------------------------------------------
def solve_hjb(
    config: HJBConfig | None = None,
    method: Method | str = "policy_iteration",
    *,
    progress: bool | ProgressFn = False,
    max_iterations: int | None = None,
) -> HJBSolution:
    """Solve the discrete HJB equation (eq. 20, boundary eq. 23) on ``config``'s grid.

    ``method`` is one of :data:`METHODS` (see the module docstring); all reach the same
    fixed point. ``progress`` prints iteration lines to stderr (or calls a function with
    them). ``max_iterations`` defaults to 10 million sweeps (value iteration) or 200
    policies. Always solves; :func:`auv_gym.hjb.relative.cache.load_or_solve` is the cached entry.

    Returns an :class:`~auv_gym.hjb.relative.solution.HJBSolution` with ``value`` and ``control``
    tables of shape ``(n_r + 1, n_phi)`` and the convergence data.
    """
    config = HJBConfig() if config is None else config
    if not isinstance(config, HJBConfig):
        raise TypeError(f"config must be an HJBConfig; got {type(config).__name__}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    report = _printer(progress)
    t0 = time.perf_counter()
    split = control_split(config)
    if method == "policy_iteration":
        value, index, iterations, history, (residual, rho_plus, rho_minus) = _policy_iteration(
            config, report, max_iterations or 200, split
        )
        index = np.concatenate([index[:1], index, index[-1:]])  # absorbing rows: neighbour's
        # dt is least at |u| = 1, the first and last controls (the running cost is >= 1)
        c_min = float(min(np.min(split.inv_q[0]), np.min(split.inv_q[-1])))
        error_bound = residual_error_bound(config, value, rho_plus, rho_minus, c_min)
    else:
        value, index, iterations, history, residual = _value_iteration(
            config, str(method), split, report, max_iterations or 10_000_000
        )
        error_bound = value_error_bound(config, value, control_set(config)[index])
    return HJBSolution(
        config=config,
        r=r_grid(config),
        phi=phi_grid(config),
        value=value,
        control=control_set(config)[index],
        method=str(method),
        iterations=iterations,
        residual=residual,
        error_bound=error_bound,
        wall_time=time.perf_counter() - t0,
        history=np.asarray(history, dtype=np.float64),
    )
