"""Linear solves of the chain under a fixed feedback: policy evaluation and hitting times.

Under a fixed feedback ``u(x)`` the chain's cost-to-go solves the sparse linear system
``Q (I - P_u) W = Q c_u dt_u`` (:func:`~auv_gym.hjb.relative.chain.policy_system`, rows scaled by
``Q``). Here:

- :func:`nested_dissection_order` and :class:`PolicyLU` -- its sparse LU (SuperLU) in a
  nested-dissection order;
- :class:`PolicyEvaluator` -- successive solves for policy iteration that reuse one LU as
  a GMRES preconditioner (:func:`gmres`) while few controls change;
- :func:`evaluate_policy` -- the cost-to-go of a feedback table (eq. 9 on the chain) and
  :func:`expected_exit_time` -- ``E[T]`` by the backward Kolmogorov equation (Fig. 5);
- :func:`value_error_bound`, :func:`residual_error_bound` -- proven bounds on
  ``max |V - V*|`` for a value table.

Nothing here depends on the solution or the solvers modules (import order
``config -> chain -> policy -> solution -> solvers -> cache``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from auv_gym.hjb.bounds import residual_excess, sup_error_bound
from auv_gym.hjb.relative.chain import (
    boundary_values,
    pad_rows,
    phi_grid,
    policy_system,
    r_grid,
    transitions,
)
from auv_gym.hjb.relative.config import HJBConfig

__all__ = [
    "GMRES_MAX_CHANGED",
    "GMRES_MAX_STEPS",
    "INEXACT_STEPS",
    "SOLVE_RTOL",
    "PolicyEvaluator",
    "PolicyLU",
    "evaluate_policy",
    "expected_exit_time",
    "gmres",
    "min_step_cost",
    "residual_error_bound",
    "value_error_bound",
    "nested_dissection_order",
    "policy_system",
]

#: A GMRES policy solve is accepted when its per-step residual ``max |(c - A w) / Q|`` is
#: below ``SOLVE_RTOL * max(1, max |w|)`` (a direct LU solve reaches about 5e-16 here);
#: with ``A = Q (I - P)`` that residual is in units of ``V`` per chain step.
SOLVE_RTOL = 2e-15

#: GMRES steps with the reused LU before the matrix is refactored instead.
GMRES_MAX_STEPS = 40

#: On grids above :data:`auv_gym.hjb.relative.solvers.COARSE_START_NODES`, intermediate policies
#: are evaluated only approximately, by this many GMRES steps preconditioned with the last
#: LU ("optimistic" policy iteration, Puterman §6.5); once the policy stops changing it is
#: evaluated exactly and checked again, so the result is still the exact fixed point.
INEXACT_STEPS = 10

#: GMRES with the reused LU is tried only when at most this fraction of the controls
#: changed since the factorised policy (a bigger change needs too many steps).
GMRES_MAX_CHANGED = 0.002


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


class PolicyEvaluator:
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
                x = gmres(a, self.lu.solve, rhs, x0, INEXACT_STEPS, converged)
                return x, converged(x)
            if self.changed <= GMRES_MAX_CHANGED:
                x = gmres(a, self.lu.solve, rhs, x0, GMRES_MAX_STEPS, converged)
                if converged(x):
                    return x, True
        return np.asarray(self._factor(a).solve(rhs)), True


def gmres(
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


def min_step_cost(config: HJBConfig) -> float:
    """Least cost of one chain step at an interior node, over every ``|u| <= 1``:
    ``min (1 + eps u^2) dt(x, u) >= min_x min(dt(x, +1), dt(x, -1))`` (``Q`` is convex in
    ``u``, so ``dt`` is smallest at ``|u| = 1``)."""
    r = r_grid(config)[1:-1, None]
    phi = phi_grid(config)[None, :]
    return float(min(np.min(transitions(config, r, phi, u).dt) for u in (-1.0, 1.0)))


def _step_gap(config: HJBConfig, control: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(T_u W - W, A, rhs)`` at the interior nodes (flattened) for a control table."""
    a, rhs = policy_system(config, control)
    return (rhs - a @ w) / a.diagonal(), a, rhs


def residual_error_bound(
    config: HJBConfig,
    value: np.ndarray,
    rho_plus: float,
    rho_minus: float,
    c_min: float | None = None,
) -> float:
    """A proven bound on ``max |V - V*|`` from residuals alone: ``rho_plus >= max (T_mu V
    - V)`` for some policy ``mu`` and ``rho_minus >= max (V - T V)`` (policy iteration:
    ``mu`` its final policy, whose value ``V`` is to round-off). See
    :func:`auv_gym.hjb.bounds.residual_excess` and :func:`auv_gym.hjb.bounds.sup_error_bound`;
    ``c_min``: a lower bound on the cost of a step (default :func:`min_step_cost`).
    """
    v = np.asarray(value, dtype=np.float64)[1:-1]
    c_min = min_step_cost(config) if c_min is None else c_min
    return sup_error_bound(v, residual_excess(v, rho_plus, c_min), rho_minus, c_min)


def value_error_bound(config: HJBConfig, value: np.ndarray, control: np.ndarray) -> float:
    """A proven bound on ``max |V - V*|``, ``V*`` the chain's fixed point (eq. 20).

    ``value`` and ``control`` are ``(n_r + 1, n_phi)`` tables, ``control`` the greedy
    policy ``mu`` of ``value`` (value iteration). ``mu``'s value ``J_mu`` (one sparse LU
    solve) bounds ``V*`` from above (tight: value iteration from ``V = 0`` stays below
    ``V*``); the round-off of ``J_mu`` and the side ``V - V*`` are bounded through the
    residuals and the least step cost (:func:`auv_gym.hjb.bounds.residual_excess`,
    :func:`auv_gym.hjb.bounds.sup_error_bound`); ``inf`` where ``mu`` may be improper.
    """
    v = np.asarray(value, dtype=np.float64)[1:-1].ravel()
    ctl = np.asarray(control, dtype=np.float64)[1:-1]
    c_min = min_step_cost(config)
    gap, a, rhs = _step_gap(config, ctl, v)
    try:
        w = PolicyLU(a, (config.n_r - 1, config.n_phi)).solve(rhs)
    except RuntimeError:  # a singular matrix: mu is improper
        return float("inf")
    if not np.all(np.isfinite(w)):
        return float("inf")
    w_gap = (rhs - a @ w) / a.diagonal()
    upper = (w - v) + residual_excess(w, float(np.max(w_gap)), c_min)
    return sup_error_bound(v, upper, float(np.max(-gap)), c_min)
