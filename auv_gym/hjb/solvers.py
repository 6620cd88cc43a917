"""Solvers for the discrete HJB equation (eq. 20) and linear solves under a fixed feedback.

All three methods compute the same fixed point ``V = min_u {P_u V + (1 + eps u^2) dt_u}``
of the Kushner–Dupuis chain (:mod:`auv_gym.hjb.chain`) over the finite control set:

- ``"value_iteration"`` -- the paper's method: Jacobi value iteration, every node updated
  from the previous sweep, stopped when the sup-norm change of a sweep is below ``tol``.
- ``"gauss_seidel"`` -- value iteration with red–black Gauss–Seidel sweeps (nodes with
  even ``i + j`` first, then odd ones from the new even values); same stopping rule.
- ``"policy_iteration"`` -- Howard's policy iteration (Puterman, *Markov Decision
  Processes*, §6.4 / §10): evaluate the policy exactly, ``Q (I - P_pi) V = Q c_pi dt``,
  by a sparse LU (SuperLU in a nested-dissection order, :class:`PolicyLU`), improve it
  greedily, stop when no control changes. Later policies reuse the last LU as a GMRES
  preconditioner when few controls changed. On grids above :data:`COARSE_START_NODES`
  the first policy is the greedy policy of the solution on a twice coarser grid (solved
  the same way, recursively), and intermediate policies are evaluated only approximately
  (a few preconditioned GMRES steps; "optimistic" policy iteration); the policy that
  stops changing is then evaluated exactly and checked once more, so every grid ends at
  the exact fixed point (Bellman residual at round-off, ~1e-13).

Value iteration's stopping rule bounds the change, not the error: near the fixed point the
error is about ``change / (1 - lambda)``, where ``lambda`` is the contraction factor of a
sweep (estimated from the ratio of successive changes and reported as
``HJBSolution.error_bound``).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Literal

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from auv_gym.hjb.chain import (
    ControlSplit,
    boundary_values,
    control_set,
    control_split,
    pad_rows,
    phi_grid,
    policy_system,
    r_grid,
)
from auv_gym.hjb.config import HJBConfig
from auv_gym.hjb.solution import HJBSolution

Method = Literal["value_iteration", "gauss_seidel", "policy_iteration"]
METHODS: tuple[str, ...] = ("value_iteration", "gauss_seidel", "policy_iteration")

#: Interior-node count above which policy iteration starts from a coarser grid's policy.
COARSE_START_NODES = 40_000

#: Policy iteration keeps a node's control unless another is better by more than this
#: (relative to ``max(1, |V|)``): round-off must not make it cycle between tied controls.
IMPROVEMENT_TOL = 1e-12

#: A GMRES policy solve is accepted when its per-step residual ``max |(c - A w) / Q|`` is
#: below ``SOLVE_RTOL * max(1, max |w|)`` (a direct LU solve reaches about 5e-16 here);
#: with ``A = Q (I - P)`` that residual is in units of ``V`` per chain step.
SOLVE_RTOL = 2e-15

#: GMRES steps with the reused LU before the matrix is refactored instead.
GMRES_MAX_STEPS = 40

#: On grids above :data:`COARSE_START_NODES`, intermediate policies are evaluated only
#: approximately, by this many GMRES steps preconditioned with the last LU ("optimistic"
#: policy iteration, Puterman §6.5); once the policy stops changing it is evaluated
#: exactly and checked again, so the result is still the exact fixed point.
INEXACT_STEPS = 10

#: At most this many approximate evaluations in a row before an exact one.
MAX_INEXACT_IN_A_ROW = 4

#: GMRES with the reused LU is tried only when at most this fraction of the controls
#: changed since the factorised policy (a bigger change needs too many steps).
GMRES_MAX_CHANGED = 0.002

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


def _contraction_bound(history: list[float]) -> float:
    """A posteriori error estimate ``change * lambda / (1 - lambda)`` from the last changes."""
    if len(history) < 20 or history[-1] == 0.0:
        return history[-1] if history else 0.0
    lam = (history[-1] / history[-11]) ** 0.1
    if not lam < 1.0:
        return math.inf
    return history[-1] * lam / (1.0 - lam)


# -- policy iteration -------------------------------------------------------------------------
def nested_dissection_order(n_rows: int, n_cols: int, leaf: int = 16) -> np.ndarray:
    """Nested-dissection ordering of an ``n_rows x n_cols`` grid, periodic in columns.

    George's geometric nested dissection (George & Liu, *Computer Solution of Large Sparse
    Positive Definite Systems*, ch. 8): column 0 cuts the periodic ring into a strip and
    goes last; the strip is split recursively by a middle line across its longer side,
    each separator ordered after the two halves it separates. Returns a permutation of the
    flattened (row-major) node indices; for the 5-point stencil its LU fill is
    ``O(N log N)``, and SuperLU factorises it 2–3x faster than with its own orderings.
    """
    idx = np.arange(n_rows * n_cols).reshape(n_rows, n_cols)
    order: list[np.ndarray] = []

    def split(i0: int, i1: int, j0: int, j1: int) -> None:
        h, w = i1 - i0, j1 - j0
        if h <= 0 or w <= 0:
            return
        if h * w <= leaf or (h < 3 and w < 3):
            order.append(idx[i0:i1, j0:j1].ravel())
        elif h >= w:
            m = (i0 + i1) // 2
            split(i0, m, j0, j1)
            split(m + 1, i1, j0, j1)
            order.append(idx[m, j0:j1].ravel())
        else:
            m = (j0 + j1) // 2
            split(i0, i1, j0, m)
            split(i0, i1, m + 1, j1)
            order.append(idx[i0:i1, m].ravel())

    split(0, n_rows, 1, n_cols)
    order.append(idx[:, 0].ravel())
    return np.concatenate(order)


class PolicyLU:
    """Sparse LU of a policy matrix ``Q (I - P)`` in nested-dissection order (SuperLU).

    The matrix is a row diagonally dominant M-matrix with a symmetric sparsity pattern, so
    the LU needs no pivoting (SuperLU's symmetric mode, diagonal pivots). The grid shape
    ``(n_rows, n_cols)`` of the unknowns gives the ordering
    (:func:`nested_dissection_order`).
    """

    def __init__(self, a: sp.spmatrix, grid_shape: tuple[int, int]) -> None:
        self.perm = nested_dissection_order(*grid_shape)
        a = sp.csr_matrix(a)[self.perm][:, self.perm]
        self.lu = spla.splu(
            sp.csc_matrix(a),
            permc_spec="NATURAL",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``A^{-1} b`` for a vector ``b``."""
        x = np.empty_like(b)
        x[self.perm] = self.lu.solve(b[self.perm])
        return x


class _PolicyEvaluator:
    """Exact solves of successive policy systems ``A_k w = c_k`` that reuse one LU.

    Consecutive policies differ in few nodes, so the LU of an earlier matrix is an almost
    exact preconditioner for GMRES on the new one (a low-rank, small-norm change). A solve
    is accepted only if its per-step residual is at round-off level relative to
    the scale of the solution (:data:`SOLVE_RTOL`); otherwise the matrix is refactored and
    solved directly. Either way
    the result is the exact policy value to round-off.
    """

    def __init__(self, grid_shape: tuple[int, int]) -> None:
        self.grid_shape = grid_shape
        self.lu: PolicyLU | None = None
        self.factorizations = 0
        self.changed = 0.0  # fraction of rows changed since the factorised matrix

    def _factor(self, a: sp.csc_matrix) -> PolicyLU:
        self.lu = PolicyLU(a, self.grid_shape)
        self.factorizations += 1
        self.changed = 0.0
        return self.lu

    def solve(
        self,
        a: sp.csc_matrix,
        rhs: np.ndarray,
        x0: np.ndarray | None,
        changed: float = 1.0,
        exact: bool = True,
    ) -> tuple[np.ndarray, bool]:
        """Solve ``a x = rhs``; returns ``(x, is_exact)``.

        ``changed`` is the fraction of rows changed since the previous call. With
        ``exact=False`` and an LU at hand, only :data:`INEXACT_STEPS` GMRES steps are
        taken (an approximate policy value, for an intermediate policy improvement).
        """
        q = a.diagonal()
        self.changed += changed
        target = SOLVE_RTOL * max(1.0, float(np.max(np.abs(x0)))) if x0 is not None else 0.0

        def converged(x: np.ndarray) -> bool:
            return bool(np.max(np.abs((rhs - a @ x) / q)) <= target)

        if self.lu is not None and x0 is not None:
            if not exact:
                x = _gmres(a, self.lu.solve, rhs, x0, INEXACT_STEPS, converged)
                return x, converged(x)
            if self.changed <= GMRES_MAX_CHANGED:
                x = _gmres(a, self.lu.solve, rhs, x0, GMRES_MAX_STEPS, converged)
                if converged(x):
                    return x, True
        return np.asarray(self._factor(a).solve(rhs)), True


def _gmres(
    a: sp.csc_matrix,
    precondition: Callable[[np.ndarray], np.ndarray],
    b: np.ndarray,
    x0: np.ndarray,
    max_steps: int,
    converged: Callable[[np.ndarray], bool],
    check_every: int = 5,
) -> np.ndarray:
    """Right-preconditioned GMRES (Saad, *Iterative Methods for Sparse Linear Systems*, §9.3).

    One cycle of at most ``max_steps`` Arnoldi steps (classical Gram–Schmidt, applied
    twice); every ``check_every`` steps the iterate is formed and returned if
    ``converged(x)`` (the caller's sup-norm test, which the 2-norm residual of GMRES does
    not bound tightly). Returns the last iterate otherwise.
    (``scipy.sparse.linalg.gmres`` spends most of its time in Python bookkeeping here.)
    """
    r0 = b - a @ x0
    beta = float(np.linalg.norm(r0))
    if beta == 0.0 or converged(x0):
        return x0
    basis = np.zeros((max_steps + 1, b.size))
    hess = np.zeros((max_steps + 1, max_steps))
    basis[0] = r0 / beta
    cs = np.zeros(max_steps)
    sn = np.zeros(max_steps)
    g = np.zeros(max_steps + 1)
    g[0] = beta

    def iterate(m: int) -> np.ndarray:
        y = np.linalg.solve(np.triu(hess[:m, :m]), g[:m])
        return np.asarray(x0 + precondition(y @ basis[:m]))

    x = x0
    for k in range(max_steps):
        w = a @ precondition(basis[k])
        for _ in range(2):
            h = basis[: k + 1] @ w
            w -= h @ basis[: k + 1]
            hess[: k + 1, k] += h
        hess[k + 1, k] = float(np.linalg.norm(w))
        if hess[k + 1, k] > 0.0:
            basis[k + 1] = w / hess[k + 1, k]
        for j in range(k):  # apply the earlier Givens rotations to the new column
            t = cs[j] * hess[j, k] + sn[j] * hess[j + 1, k]
            hess[j + 1, k] = -sn[j] * hess[j, k] + cs[j] * hess[j + 1, k]
            hess[j, k] = t
        den = float(np.hypot(hess[k, k], hess[k + 1, k]))
        cs[k], sn[k] = hess[k, k] / den, hess[k + 1, k] / den
        hess[k, k], hess[k + 1, k] = den, 0.0
        g[k + 1] = -sn[k] * g[k]
        g[k] = cs[k] * g[k]
        last = k + 1 == max_steps or g[k + 1] == 0.0
        if (k + 1) % check_every == 0 or last:
            x = iterate(k + 1)
            if converged(x) or last:
                return x
    return x


def evaluate_policy(
    config: HJBConfig,
    control: np.ndarray,
    running_cost: np.ndarray | float | None = None,
    boundary: tuple[float, float] | None = None,
) -> np.ndarray:
    """Cost-to-go of the chain under a fixed feedback, by one sparse direct solve.

    ``control`` is an ``(n_r + 1, n_phi)`` (or interior ``(n_r - 1, n_phi)``) table of
    controls in ``[-1, 1]``. Returns the ``(n_r + 1, n_phi)`` table ``W`` solving
    ``W = P_u W + running_cost * dt_u`` inside with ``W = boundary`` on the absorbing rows
    (defaults: running cost ``1 + eps u^2`` and eq. 23, i.e. the cost functional eq. 9 of
    the feedback on the chain).
    """
    control = np.asarray(control, dtype=np.float64)
    if control.shape == (config.n_r + 1, config.n_phi):
        control = control[1:-1]
    if not np.all(np.abs(control) <= 1.0):
        raise ValueError("control values must lie in [-1, 1]")
    cost = None if running_cost is None else np.asarray(running_cost, dtype=np.float64)
    if cost is not None and cost.shape == (config.n_r + 1, config.n_phi):
        cost = cost[1:-1]
    a, rhs = policy_system(config, control, cost, boundary)
    interior = PolicyLU(a, (config.n_r - 1, config.n_phi)).solve(rhs)
    lo, hi = boundary_values(config) if boundary is None else boundary
    out = pad_rows(config, interior.reshape(config.n_r - 1, config.n_phi))
    out[0], out[-1] = lo, hi
    return out


def expected_exit_time(config: HJBConfig, control: np.ndarray) -> np.ndarray:
    """``E[T]`` of the chain under a feedback table: backward Kolmogorov ``L^u T + 1 = 0``.

    ``T`` is the first time the chain reaches ``r = delta`` or ``r = r_max`` (``T = 0``
    there); returns an ``(n_r + 1, n_phi)`` table (Fig. 5 under the optimal feedback).
    """
    return evaluate_policy(config, control, running_cost=1.0, boundary=(0.0, 0.0))


def _coarse(config: HJBConfig) -> HJBConfig:
    return config.replace(n_r=max(2, config.n_r // 2), n_phi=max(4, 2 * (config.n_phi // 4)))


def _interpolate_value(fine: HJBConfig, coarse: HJBSolution) -> np.ndarray:
    r, phi = np.meshgrid(r_grid(fine), phi_grid(fine), indexing="ij")
    return pad_rows(fine, coarse.value_at(r, phi)[1:-1])


def _policy_iteration(
    config: HJBConfig,
    report: ProgressFn | None,
    max_iterations: int,
    split: ControlSplit | None = None,
) -> tuple[np.ndarray, np.ndarray, int, list[float], float]:
    """Howard's policy iteration; returns ``(V, policy index, iterations, history, residual)``."""
    split = control_split(config) if split is None else split
    u_set = control_set(config)
    n_int = (config.n_r - 1) * config.n_phi
    large = n_int > COARSE_START_NODES
    if large:
        coarse_cfg = _coarse(config)
        if report is not None:
            report(f"policy_iteration: start from {coarse_cfg.n_r}x{coarse_cfg.n_phi} grid")
        v_c = _policy_iteration(coarse_cfg, report, max_iterations)[0]
        coarse_sol = HJBSolution.from_tables(
            coarse_cfg, v_c, np.zeros_like(v_c), method="policy_iteration"
        )
        guess = _interpolate_value(config, coarse_sol)
    else:
        # Straight-line time plus turning time: a proper policy pointing at the target.
        r = r_grid(config)[:, None]
        phi = phi_grid(config)[None, :]
        guess = pad_rows(
            config, ((r - config.delta) / config.v + config.rho_min * np.abs(phi))[1:-1]
        )
    policy = np.argmin(bellman_candidates(split, guess), axis=0)
    history: list[float] = []
    evaluator = _PolicyEvaluator((config.n_r - 1, config.n_phi))
    changed = 1.0
    value: np.ndarray | None = None
    inexact_in_a_row = 0
    want_exact = True
    t0 = time.perf_counter()
    for it in range(1, max_iterations + 1):
        a, rhs = policy_system(config, u_set[policy])
        x0 = None if value is None else value[1:-1].ravel()
        exact_request = not large or want_exact or inexact_in_a_row >= MAX_INEXACT_IN_A_ROW
        x, exact = evaluator.solve(a, rhs, x0, changed, exact=exact_request)
        inexact_in_a_row = 0 if exact else inexact_in_a_row + 1
        value = pad_rows(config, x.reshape(policy.shape))
        cand = bellman_candidates(split, value)
        best = cand.min(axis=0)
        current = np.take_along_axis(cand, policy[None], axis=0)[0]
        improve = current - best > IMPROVEMENT_TOL * np.maximum(1.0, np.abs(best))
        n_changed = int(np.count_nonzero(improve))
        residual = float(np.max(np.abs(best - value[1:-1])))
        history.append(residual)
        if report is not None:
            report(
                f"policy_iteration {config.n_r}x{config.n_phi}: iteration {it}, "
                f"{'exact' if exact else 'approximate'} evaluation, "
                f"{n_changed} controls changed, Bellman residual {residual:.3e}, "
                f"{evaluator.factorizations} LU, {time.perf_counter() - t0:.1f} s"
            )
        if n_changed == 0:
            if exact:
                return value, policy, it, history, residual
            want_exact = True  # the policy is stable on an approximate value: check it
            changed = 0.0
            continue
        want_exact = False
        policy = np.where(improve, np.argmin(cand, axis=0), policy)
        changed = n_changed / policy.size
    raise RuntimeError(f"policy iteration did not converge in {max_iterations} iterations")


# -- entry point ------------------------------------------------------------------------------
def solve_hjb(
    config: HJBConfig | None = None,
    method: Method | str = "policy_iteration",
    *,
    progress: bool | ProgressFn = False,
    max_iterations: int | None = None,
    cache: bool = False,
    cache_dir: str | None = None,
) -> HJBSolution:
    """Solve the discrete HJB equation (eq. 20, boundary eq. 23) on ``config``'s grid.

    ``method`` is one of :data:`METHODS` (see the module docstring); all reach the same
    fixed point. ``progress`` prints iteration lines to stderr (or calls a function with
    them). ``max_iterations`` defaults to 10 million sweeps (value iteration) or 200
    policies. With ``cache=True`` a solution stored for the same config is loaded instead
    (see :mod:`auv_gym.hjb.cache`), and a new one is stored.

    Returns an :class:`~auv_gym.hjb.solution.HJBSolution` with ``value`` and ``control``
    tables of shape ``(n_r + 1, n_phi)`` and the convergence data.
    """
    config = HJBConfig() if config is None else config
    if not isinstance(config, HJBConfig):
        raise TypeError(f"config must be an HJBConfig; got {type(config).__name__}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    if cache:
        from auv_gym.hjb.cache import load_or_solve

        return load_or_solve(config, method=method, cache_dir=cache_dir, progress=progress)
    report = _printer(progress)
    t0 = time.perf_counter()
    split = control_split(config)
    if method == "policy_iteration":
        value, index, iterations, history, residual = _policy_iteration(
            config, report, max_iterations or 200, split
        )
        error_bound = 0.0
        index = np.concatenate([index[:1], index, index[-1:]])  # absorbing rows: neighbour's
    else:
        value = _initial_value(config)
        sweep = (
            _jacobi_sweep(split) if method == "value_iteration" else _red_black_sweep(config, split)
        )
        iterations, history = _value_iteration_loop(
            config, sweep, value, max_iterations or 10_000_000, report, str(method)
        )
        error_bound = _contraction_bound(history)
        index = greedy_control_index(config, value, split)
        residual = float(np.max(np.abs(bellman_candidates(split, value).min(axis=0) - value[1:-1])))
    wall = time.perf_counter() - t0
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
        wall_time=wall,
        history=np.asarray(history, dtype=np.float64),
    )
