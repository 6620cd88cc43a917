"""A certified upper bound on the information any policy can gather in one
``AUVInformative-v0`` episode, given its noise (the proof is in docs/MODEL.md §6)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auv_gym.fields import UncertaintyField

FloatArray = NDArray[np.float64]

#: Relative slack on the largest current speed (float32 nodes, float64 interpolation).
SPEED_SLACK = 1e-6

#: Relative slack on a square's maximum (bilinear weights sum to 1 up to rounding).
ROUNDING_SLACK = 1e-12

_SPEEDS: dict[int, tuple[Any, float]] = {}
_SQUARES: dict[tuple[int, float], tuple[UncertaintyField, FloatArray, FloatArray]] = {}


def max_current_speed(bank: Any) -> float:
    """The largest current speed at any node of any field of ``bank`` (0 for ``None``):
    bilinear interpolation of a vector field never exceeds it, and the placements' D4
    symmetries preserve length."""
    if bank is None:
        return 0.0
    hit = _SPEEDS.get(id(bank))
    if hit is not None and hit[0] is bank:
        return hit[1]
    top = 0.0
    for i in range(bank.size):
        c = bank.node_currents(i).astype(np.float64)
        top = max(top, float(np.hypot(c[0], c[1]).max()))
    top *= 1.0 + SPEED_SLACK
    _SPEEDS[id(bank)] = (bank, top)
    return top


def square_maxima(field: UncertaintyField, d_r: float) -> tuple[FloatArray, FloatArray]:
    """Centres ``(m, 2)`` and ``max(0, R_max)`` ``(m,)`` of the squares of side ``d_r / sqrt 2``
    tiling the field's box from its lower-left corner: ``R_max`` is the largest node of the
    grid cells a square meets, so bilinear ``R`` never exceeds it inside the square."""
    key = (id(field), float(d_r))
    hit = _SQUARES.get(key)
    if hit is not None and hit[0] is field:
        return hit[1], hit[2]
    a = d_r / math.sqrt(2.0)
    x0, x1, y0, y1 = field.bounds
    nx, ny = math.ceil((x1 - x0) / a), math.ceil((y1 - y0) / a)
    xe = np.minimum(x0 + a * np.arange(nx + 1), x1)
    ye = np.minimum(y0 + a * np.arange(ny + 1), y1)
    ix = _node_ranges(field.lon, xe)
    iy = _node_ranges(field.lat, ye)
    vals = field.values
    top = np.empty((ny, nx))
    for j in range(ny):
        band = vals[iy[j, 0] : iy[j, 1] + 1]
        for i in range(nx):
            top[j, i] = band[:, ix[i, 0] : ix[i, 1] + 1].max()
    cx, cy = np.meshgrid(0.5 * (xe[:-1] + xe[1:]), 0.5 * (ye[:-1] + ye[1:]))
    centres = np.stack([cx.ravel(), cy.ravel()], axis=1)
    out = np.maximum(top.ravel(), 0.0) * (1.0 + ROUNDING_SLACK)
    _SQUARES[key] = (field, centres, out)
    return centres, out


def _node_ranges(axis: FloatArray, edges: FloatArray) -> NDArray[np.intp]:
    """``(len(edges) - 1, 2)``: first and last node of the grid cells meeting each interval."""
    last = axis.size - 1
    lo = np.clip(np.searchsorted(axis, edges[:-1], side="right") - 1, 0, last - 1)
    hi = np.clip(np.searchsorted(axis, edges[1:], side="left"), 1, last)
    return np.stack([lo, np.maximum(hi, lo + 1)], axis=1)


def noise_sums(state: Any, noise_chunk: int, n_substeps: int, steps: int) -> FloatArray:
    """``(steps + 1, 2)``: ``S_k``, the sum of every standard normal of the first ``k``
    steps (all substeps), redrawn from the generator ``state`` the episode's noise
    started from, in the env's chunks."""
    rng = np.random.default_rng()
    rng.bit_generator.state = state
    chunks = []
    drawn = 0
    while drawn < steps:
        chunk = rng.standard_normal(noise_chunk * n_substeps * 2)
        chunks.append(chunk.reshape(noise_chunk, n_substeps, 2).sum(axis=1))
        drawn += noise_chunk
    per_step = np.concatenate(chunks)[:steps]
    return np.concatenate([np.zeros((1, 2)), np.cumsum(per_step, axis=0)])


def max_chain(sums: FloatArray, v_max: float, dt: float, noise_scale: float, d_r: float) -> int:
    """``N*``: the most consecutive intervals ``(a, b]`` of ``0..M`` with
    ``v_max (b - a) dt + noise_scale |S_b - S_a| > d_r`` (dynamic programming; an
    interval of at least ``l0`` steps always qualifies)."""
    m = sums.shape[0] - 1
    l0 = int(math.floor(d_r / (v_max * dt))) + 1 if v_max > 0 else m + 1
    f = np.full(m + 1, -np.inf)
    g = np.full(m + 1, -np.inf)  # prefix maxima of f
    f[0] = g[0] = 0.0
    lags = np.arange(1, min(l0, m + 1))
    drift = v_max * lags * dt
    for b in range(1, m + 1):
        best = g[b - l0] if b >= l0 else -np.inf
        w = lags[lags <= b]
        if w.size and noise_scale > 0:
            jump = np.hypot(*(sums[b] - sums[b - w]).T)
            ok = drift[: w.size] + noise_scale * jump > d_r
            if ok.any():
                best = max(best, float(f[b - w][ok].max()))
        f[b] = best + 1.0
        g[b] = max(g[b - 1], f[b])
    return int(g[m])


def upper_bound(
    field: UncertaintyField,
    start: FloatArray,
    end: FloatArray,
    sums: FloatArray,
    *,
    v_max: float,
    dt: float,
    noise_scale: float,
    d_r: float,
    delta: float,
) -> float:
    """The bound ``U`` of MODEL.md §6 for one episode: the ``N* + 1`` largest square maxima
    among the squares that can meet the reach ellipse."""
    m = sums.shape[0] - 1
    k = max_chain(sums, v_max, dt, noise_scale, d_r) + 1
    spread = float(np.hypot(sums[:, 0], sums[:, 1]).max())
    reach = delta + v_max * m * dt + 3.0 * noise_scale * spread
    centres, top = square_maxima(field, d_r)
    dist = np.hypot(*(centres - start).T) + np.hypot(*(centres - end).T)
    vals = np.sort(top[dist <= reach + d_r])[::-1]
    return float(vals[:k].sum())


def episode_bound(core: Any, i: int) -> float:
    """:func:`upper_bound` of sub-environment ``i``'s running episode of an
    :class:`~auv_gym.envs.informative_core.InformativeCore`."""
    phys, cfg = core.phys, core.config
    steps = cfg.max_steps
    sums = noise_sums(core.noise_states[i], phys.noise_chunk, phys.n_substeps, steps)
    return upper_bound(
        core.fields.fields[int(core.field[i])], core.start[i], core.end[i], sums,
        v_max=phys.v + max_current_speed(core.currents), dt=phys.dt,
        noise_scale=phys.sigma * math.sqrt(phys.substep_dt), d_r=cfg.d_r, delta=phys.delta,
    )  # fmt: skip
