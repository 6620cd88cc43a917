"""Numba kernels of the world-frame Kushner–Dupuis chain (docs/MODEL.md §5).

Tables are indexed ``[k, i, j]`` = (heading ``theta_k``, ``x_i``, ``y_j``), shape
``(n_theta, nx, ny)``; ``fixed[i, j]`` is 0 at free nodes, 1 in the target ball (``V = 0``)
and 2 on the box edge (``V = boundary_penalty``). At a free node, with
``b = (v cos theta_k + c_x, v sin theta_k + c_y, u / rho_min)``, ``d = sigma^2 / (2 h^2)``,
``a = 1 / (rho_min h_theta)``:

    S    = sum over x +- h, y +- h of (d + b^{+-} / h) V(neighbour)     (no u in it)
    Q0   = 4 d + (|b_x| + |b_y|) / h
    N(u) = S + 1 + eps u^2 + a |u| V(theta +- h_theta)    (the side of sign u)
    D(u) = Q0 + a |u|                                      (= Q(s, u) of the chain)
    T_u V = N(u) / D(u)

``T_u V`` is the chain's Bellman operator (probabilities ``(d + b^{+-}/h)/D``,
``a |u| / D``, time step ``1 / D``). :func:`local_min` minimises it over continuous
``|u| <= 1`` exactly, in closed form (the branch towards the smaller heading neighbour,
then the root of a quadratic); at the fixed point ``V = min_u T_u V`` this minimiser is
the constant-Q one of docs/MODEL.md §5, ``argmin_u N(u) - V D(u)``.
"""

from __future__ import annotations

import math

import numpy as np

from auv_gym.validation import require_extra

numba = require_extra(
    "numba", "oracle", "the world-frame HJB oracle solver (auv_gym.hjb.solve_leg)"
)

FREE, TARGET, EDGE = 0, 1, 2


@numba.njit(cache=True, inline="always")
def local_min(
    s: float, q0: float, vp: float, vm: float, a: float, eps: float
) -> tuple[float, float]:
    """``(min_u T_u V, u)`` over continuous ``u`` in ``[-1, 1]``, exactly.

    For a fixed ``|u|``, ``T_u V`` increases with the heading neighbour's value, so the
    branch towards the smaller of ``vp`` (``u >= 0``, taken on ties) and ``vm`` is the
    better one. On it, with ``w = |u|`` and ``vt`` that neighbour, ``T_u V = (S + 1 +
    eps w^2 + a w vt) / (Q0 + a w)``, whose derivative has the numerator
    ``eps a w^2 + 2 eps Q0 w - a G``, ``G = S + 1 - Q0 vt``: ``w = 0`` if ``G <= 0``,
    ``w = 1`` if ``G >= eps (2 Q0 / a + 1)`` (the root is then beyond 1), else the
    positive root ``a G / (eps Q0 + sqrt(eps^2 Q0^2 + eps a^2 G))``.
    """
    if vp <= vm:
        vt = vp
        sign = 1.0
    else:
        vt = vm
        sign = -1.0
    g = s + 1.0 - q0 * vt
    if g <= 0.0:
        w = 0.0
    elif g >= eps * (2.0 * q0 / a + 1.0):
        w = 1.0
    else:
        w = a * g / (eps * q0 + math.sqrt(eps * eps * q0 * q0 + eps * a * a * g))
    return (s + 1.0 + eps * w * w + a * w * vt) / (q0 + a * w), sign * w


@numba.njit(cache=True, inline="always")
def _spatial(
    value: np.ndarray, k: int, i: int, j: int, bx: float, by: float, d: float, inv_h: float
) -> tuple[float, float]:
    """``(S, Q0)`` of node ``(k, i, j)`` (neighbour indices clamped to the table)."""
    nx, ny = value.shape[1], value.shape[2]
    ip, im = min(i + 1, nx - 1), max(i - 1, 0)
    jp, jm = min(j + 1, ny - 1), max(j - 1, 0)
    wxp = d + max(bx, 0.0) * inv_h
    wxm = d + max(-bx, 0.0) * inv_h
    wyp = d + max(by, 0.0) * inv_h
    wym = d + max(-by, 0.0) * inv_h
    s = (
        wxp * value[k, ip, j]
        + wxm * value[k, im, j]
        + wyp * value[k, i, jp]
        + wym * value[k, i, jm]
    )
    return s, wxp + wxm + wyp + wym


@numba.njit(cache=True, inline="always")
def _update(
    value: np.ndarray,
    k: int,
    kp: int,
    km: int,
    i: int,
    j: int,
    bx: float,
    by: float,
    d: float,
    inv_h: float,
    a: float,
    eps: float,
) -> float:
    """Update free node ``(k, i, j)`` in place; returns the absolute change."""
    s, q0 = _spatial(value, k, i, j, bx, by, d, inv_h)
    old = value[k, i, j]
    new, _ = local_min(s, q0, value[kp, i, j], value[km, i, j], a, eps)
    value[k, i, j] = new
    return abs(new - old)


@numba.njit(cache=True)
def sweep(
    value: np.ndarray,
    fixed: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    v: float,
    d: float,
    inv_h: float,
    a: float,
    eps: float,
    forward: bool,
) -> float:
    """One Gauss–Seidel sweep in place; returns the sup-norm change.

    Headings are visited in increasing (``forward``) or decreasing order. Within heading
    ``theta_k`` the lines across the vehicle's main direction of motion (``x`` if
    ``|cos theta_k| >= |sin theta_k|``, else ``y``) are visited against its velocity, so
    that each node sees its downstream neighbours already updated (sweeping in the order
    of the characteristics); along a line the nodes are updated red–black (even, then odd
    indices), so that consecutive updates are independent and pipeline.
    """
    nt, nx, ny = value.shape
    change = 0.0
    for kk in range(nt):
        k = kk if forward else nt - 1 - kk
        kp = k + 1 if k + 1 < nt else 0
        km = k - 1 if k > 0 else nt - 1
        vx = v * cos_t[k]
        vy = v * sin_t[k]
        if abs(vx) >= abs(vy):
            for ii in range(1, nx - 1):
                i = nx - 1 - ii if vx > 0.0 else ii
                for first in (1, 2):
                    for j in range(first, ny - 1, 2):
                        if fixed[i, j] == FREE:
                            diff = _update(
                                value, k, kp, km, i, j, vx + cx[i, j], vy + cy[i, j],
                                d, inv_h, a, eps,
                            )  # fmt: skip
                            change = max(change, diff)
        else:
            for jj in range(1, ny - 1):
                j = ny - 1 - jj if vy > 0.0 else jj
                for first in (1, 2):
                    for i in range(first, nx - 1, 2):
                        if fixed[i, j] == FREE:
                            diff = _update(
                                value, k, kp, km, i, j, vx + cx[i, j], vy + cy[i, j],
                                d, inv_h, a, eps,
                            )  # fmt: skip
                            change = max(change, diff)
    return change


@numba.njit(cache=True)
def residual_and_control(
    value: np.ndarray,
    fixed: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    v: float,
    d: float,
    inv_h: float,
    a: float,
    eps: float,
    control: np.ndarray,
) -> float:
    """Fill ``control`` with the minimiser at every node; return ``max |min_u T_u V - V|``.

    The residual is over free nodes. At fixed nodes the control is the minimiser of the
    same local problem with the node treated as free (neighbour indices clamped at the
    edge), so that the table interpolates to a usable feedback up to the ball and the edge.
    """
    nt, nx, ny = value.shape
    res = 0.0
    for k in range(nt):
        kp = k + 1 if k + 1 < nt else 0
        km = k - 1 if k > 0 else nt - 1
        vx = v * cos_t[k]
        vy = v * sin_t[k]
        for i in range(nx):
            for j in range(ny):
                s, q0 = _spatial(value, k, i, j, vx + cx[i, j], vy + cy[i, j], d, inv_h)
                new, u = local_min(s, q0, value[kp, i, j], value[km, i, j], a, eps)
                control[k, i, j] = u
                if fixed[i, j] == FREE:
                    res = max(res, abs(new - value[k, i, j]))
    return res


@numba.njit(cache=True)
def policy_operator(
    value: np.ndarray,
    fixed: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    v: float,
    d: float,
    inv_h: float,
    a: float,
    eps: float,
    control: np.ndarray,
) -> np.ndarray:
    """``T_u V`` at every free node for the control table ``control`` (fixed nodes: ``V``)."""
    nt, nx, ny = value.shape
    out = value.copy()
    for k in range(nt):
        kp = k + 1 if k + 1 < nt else 0
        km = k - 1 if k > 0 else nt - 1
        for i in range(1, nx - 1):
            for j in range(1, ny - 1):
                if fixed[i, j] != FREE:
                    continue
                bx = v * cos_t[k] + cx[i, j]
                by = v * sin_t[k] + cy[i, j]
                s, q0 = _spatial(value, k, i, j, bx, by, d, inv_h)
                u = control[k, i, j]
                vt = value[kp, i, j] if u >= 0.0 else value[km, i, j]
                au = a * abs(u)
                out[k, i, j] = (s + 1.0 + eps * u * u + au * vt) / (q0 + au)
    return out


@numba.njit(cache=True)
def reference_sweep(
    value: np.ndarray,
    fixed: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    v: float,
    d: float,
    inv_h: float,
    a: float,
    eps: float,
    controls: np.ndarray,
) -> float:
    """Plain Gauss–Seidel value-iteration sweep over a finite control set (the reference).

    Natural node order (``x``, then ``y``, then heading innermost) and, at every node,
    ``min_u T_u V`` by evaluating every control of ``controls``; the chain's own form
    (no self-loop), as in docs/MODEL.md §5. Returns the sup-norm change.
    """
    nt, nx, ny = value.shape
    change = 0.0
    for i in range(1, nx - 1):
        for j in range(1, ny - 1):
            if fixed[i, j] != FREE:
                continue
            for k in range(nt):
                kp = k + 1 if k + 1 < nt else 0
                km = k - 1 if k > 0 else nt - 1
                bx = v * cos_t[k] + cx[i, j]
                by = v * sin_t[k] + cy[i, j]
                s, q0 = _spatial(value, k, i, j, bx, by, d, inv_h)
                best = math.inf
                for u in controls:
                    au = a * abs(u)
                    vt = value[kp, i, j] if u >= 0.0 else value[km, i, j]
                    val = (s + 1.0 + eps * u * u + au * vt) / (q0 + au)
                    if val < best:
                        best = val
                diff = abs(best - value[k, i, j])
                if diff > change:
                    change = diff
                value[k, i, j] = best
    return change
