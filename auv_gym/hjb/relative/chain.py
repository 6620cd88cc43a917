"""Grid and Kushner–Dupuis Markov chain approximation (eq. 20–22; docs/MODEL.md §2).

The grid has nodes ``r_i = delta + i h_r`` (``i = 0..n_r``) and periodic nodes
``phi_j = -pi + j h_phi`` (``j = 0..n_phi-1``). Rows ``i = 0`` (``r = delta``, ``V = 0``)
and ``i = n_r`` (``r = r_max``, ``V = boundary_penalty``) are absorbing; the unknowns are the
``(n_r - 1) * n_phi`` interior nodes, flattened row-major (``k = (i - 1) * n_phi + j``).

The upwind chain (Kushner & Dupuis, *Numerical Methods for Stochastic Control Problems in
Continuous Time*, 2nd ed., §5.1; the paper's eq. 20–22 with separate steps ``h_r, h_phi``)
for the drift ``b`` and diagonal diffusion ``a`` of eq. 17:

    Q(x, u)      = a_rr / h_r^2 + a_pp / h_phi^2 + |b_r| / h_r + |b_phi| / h_phi
    p(r +- h_r)  = (a_rr / (2 h_r^2)  + b_r^{+-} / h_r) / Q
    p(phi +- h)  = (a_pp / (2 h_phi^2) + b_phi^{+-} / h_phi) / Q,     f^{+-} = max(0, +-f)
    dt(x, u)     = 1 / Q

is locally consistent: ``E[d x] = b dt`` exactly and ``E[d x^2] = a dt + |b| h dt``.
Drift and diffusion come from :func:`auv_gym.dynamics.relative_drift` and
:func:`auv_gym.dynamics.relative_diffusion`; nothing here re-derives them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from auv_gym.dynamics import relative_diffusion, relative_drift
from auv_gym.hjb.relative.config import HJBConfig


def r_grid(config: HJBConfig) -> np.ndarray:
    """The ``(n_r + 1,)`` nodes ``delta + i h_r`` from ``delta`` to ``r_max``."""
    r = config.delta + config.h_r * np.arange(config.n_r + 1, dtype=np.float64)
    r[-1] = config.r_max
    return r


def phi_grid(config: HJBConfig) -> np.ndarray:
    """The ``(n_phi,)`` periodic nodes ``-pi + j h_phi``."""
    return -np.pi + config.h_phi * np.arange(config.n_phi, dtype=np.float64)


def control_set(config: HJBConfig) -> np.ndarray:
    """The ``(n_controls,)`` controls evenly spaced in ``[-1, 1]`` (``u = 0`` included)."""
    if config.n_controls == 1:
        return np.zeros(1)
    u = np.linspace(-1.0, 1.0, config.n_controls)
    return 0.5 * (u - u[::-1])  # exactly antisymmetric: u[-1 - k] == -u[k]


def boundary_values(config: HJBConfig) -> tuple[float, float]:
    """``V`` on the absorbing rows: ``(0 at r = delta, boundary_penalty at r = r_max)`` (eq. 23)."""
    return 0.0, config.boundary_penalty


class Transitions(NamedTuple):
    """Transition probabilities and time step of the chain; all arrays broadcast together.

    ``r_plus``, ``r_minus``, ``phi_plus``, ``phi_minus`` are the probabilities of moving to
    ``r + h_r``, ``r - h_r``, ``phi + h_phi``, ``phi - h_phi``; ``dt`` is the interpolation
    interval ``1 / Q``.
    """

    r_plus: np.ndarray
    r_minus: np.ndarray
    phi_plus: np.ndarray
    phi_minus: np.ndarray
    dt: np.ndarray


def transitions(
    config: HJBConfig, r: np.ndarray | float, phi: np.ndarray | float, u: np.ndarray | float
) -> Transitions:
    """Kushner–Dupuis probabilities at states ``(r, phi)`` under controls ``u`` (eq. 20–22).

    ``r``, ``phi``, ``u`` broadcast against each other; every output has the broadcast shape.
    Requires ``r > 0`` (true on the grid, where ``r >= delta``).
    """
    r_arr, phi_arr, u_arr = np.broadcast_arrays(
        np.asarray(r, dtype=np.float64),
        np.asarray(phi, dtype=np.float64),
        np.asarray(u, dtype=np.float64),
    )
    b_r, b_phi = relative_drift(
        r_arr, phi_arr, u_arr, v=config.v, sigma=config.sigma, rho_min=config.rho_min
    )
    a_rr, a_pp = relative_diffusion(r_arr, sigma=config.sigma)
    h_r, h_p = config.h_r, config.h_phi
    d_r = 0.5 * a_rr / h_r**2
    d_p = 0.5 * a_pp / h_p**2
    q = 2.0 * d_r + 2.0 * d_p + np.abs(b_r) / h_r + np.abs(b_phi) / h_p
    inv_q = 1.0 / q
    return Transitions(
        r_plus=(d_r + np.maximum(b_r, 0.0) / h_r) * inv_q,
        r_minus=(d_r + np.maximum(-b_r, 0.0) / h_r) * inv_q,
        phi_plus=(d_p + np.maximum(b_phi, 0.0) / h_p) * inv_q,
        phi_minus=(d_p + np.maximum(-b_phi, 0.0) / h_p) * inv_q,
        dt=inv_q,
    )


class ControlSplit(NamedTuple):
    """The chain at the interior nodes split into its control-free and control parts.

    With ``D = d_r`` terms and the control entering only through ``b_phi`` (eq. 15), the
    Bellman operator of eq. 20 for control ``u_k`` is

        (T_k V)_ij = (base_ij(V) + c_plus_kij V_{i,j+1} + c_minus_kij V_{i,j-1} + cost_k) / q_kij

    with ``base = d_r (V_{i+1} + V_{i-1}) + b_r^+ V_{i+1} / h_r + b_r^- V_{i-1} / h_r
    + d_p (V_{j+1} + V_{j-1})`` independent of ``u``. Shapes: ``(n_r - 1, n_phi)`` for the
    control-free arrays, ``(n_controls, n_r - 1, n_phi)`` for the others.
    """

    w_r_plus: np.ndarray  # d_r + b_r^+ / h_r
    w_r_minus: np.ndarray  # d_r + b_r^- / h_r
    d_phi: np.ndarray  # a_pp / (2 h_phi^2)
    c_plus: np.ndarray  # b_phi^+ / h_phi
    c_minus: np.ndarray  # b_phi^- / h_phi
    inv_q: np.ndarray  # dt = 1 / Q
    cost: np.ndarray  # (n_controls, 1, 1): running cost 1 + epsilon u^2


def control_split(config: HJBConfig) -> ControlSplit:
    """Precompute :class:`ControlSplit` on the interior nodes for every control."""
    r_int = r_grid(config)[1:-1, None]
    phi = phi_grid(config)[None, :]
    u = control_set(config)[:, None, None]
    b_r, _ = relative_drift(r_int, phi, 0.0, v=config.v, sigma=config.sigma, rho_min=config.rho_min)
    _, b_phi = relative_drift(r_int, phi, u, v=config.v, sigma=config.sigma, rho_min=config.rho_min)
    a_rr, a_pp = relative_diffusion(r_int + 0.0 * phi, sigma=config.sigma)
    h_r, h_p = config.h_r, config.h_phi
    d_r = 0.5 * a_rr / h_r**2
    d_p = 0.5 * a_pp / h_p**2
    w_rp = d_r + np.maximum(b_r, 0.0) / h_r
    w_rm = d_r + np.maximum(-b_r, 0.0) / h_r
    q = (w_rp + w_rm + 2.0 * d_p)[None] + np.abs(b_phi) / h_p
    return ControlSplit(
        w_r_plus=w_rp,
        w_r_minus=w_rm,
        d_phi=d_p,
        c_plus=np.maximum(b_phi, 0.0) / h_p,
        c_minus=np.maximum(-b_phi, 0.0) / h_p,
        inv_q=1.0 / q,
        cost=(1.0 + config.epsilon * u * u),
    )


def pad_rows(config: HJBConfig, interior: np.ndarray) -> np.ndarray:
    """``(n_r + 1, n_phi)`` table from ``(n_r - 1, n_phi)`` interior values and eq. 23."""
    lo, hi = boundary_values(config)
    out = np.empty((config.n_r + 1, config.n_phi))
    out[0] = lo
    out[-1] = hi
    out[1:-1] = interior
    return out


def policy_system(
    config: HJBConfig,
    control: np.ndarray,
    running_cost: np.ndarray | None = None,
    boundary: tuple[float, float] | None = None,
) -> tuple[sp.csc_matrix, np.ndarray]:
    """Sparse linear system ``A w = c`` of the chain under a fixed feedback (Kolmogorov).

    ``control`` is an ``(n_r - 1, n_phi)`` table of controls in ``[-1, 1]`` at the interior
    nodes (any values, not only the control set). The solution ``w`` (flattened interior,
    row-major) satisfies ``w = sum_x' p(x'|x, u(x)) w(x') + running_cost(x) dt(x, u(x))``
    with ``w`` fixed to ``boundary = (at delta, at r_max)`` on the absorbing rows.

    ``running_cost`` defaults to ``1 + epsilon u^2`` and ``boundary`` to eq. 23 (the
    cost-to-go of the feedback); ``running_cost = 1`` and ``boundary = (0, 0)`` give the
    expected exit time. Rows are scaled by ``Q`` (``A = Q (I - P)``), which keeps the
    matrix an M-matrix with O(1/h^2) entries.
    """
    n_int, n_phi = config.n_r - 1, config.n_phi
    control = np.asarray(control, dtype=np.float64)
    if control.shape != (n_int, n_phi):
        raise ValueError(f"control must have shape {(n_int, n_phi)}; got {control.shape}")
    r_int = r_grid(config)[1:-1, None]
    tr = transitions(config, r_int, phi_grid(config)[None, :], control)
    q = 1.0 / tr.dt
    if running_cost is None:
        running_cost = 1.0 + config.epsilon * control * control
    lo, hi = boundary_values(config) if boundary is None else boundary
    n = n_int * n_phi
    idx = np.arange(n).reshape(n_int, n_phi)
    rows = [idx.ravel()]
    cols = [idx.ravel()]
    vals = [q.ravel()]
    rhs = np.broadcast_to(np.asarray(running_cost, dtype=np.float64), (n_int, n_phi)).copy()
    # r neighbours: interior ones go in the matrix, boundary ones into the right-hand side.
    rows.append(idx[:-1].ravel())
    cols.append(idx[1:].ravel())
    vals.append(-(q * tr.r_plus)[:-1].ravel())
    rows.append(idx[1:].ravel())
    cols.append(idx[:-1].ravel())
    vals.append(-(q * tr.r_minus)[1:].ravel())
    rhs[-1] += (q * tr.r_plus)[-1] * hi
    rhs[0] += (q * tr.r_minus)[0] * lo
    # phi neighbours: periodic.
    rows.append(idx.ravel())
    cols.append(np.roll(idx, -1, axis=1).ravel())
    vals.append(-(q * tr.phi_plus).ravel())
    rows.append(idx.ravel())
    cols.append(np.roll(idx, 1, axis=1).ravel())
    vals.append(-(q * tr.phi_minus).ravel())
    a = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
    return a, rhs.ravel()
