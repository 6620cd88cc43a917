"""Simulated annealing with incremental ``R_tot`` (Algorithm 1, docs/MODEL.md §1).

A move changes one point, so ``Delta R_tot`` is computed in O(N) from a cached closeness
matrix and the per-point count of earlier points within ``D_R`` (:class:`ChainState`),
instead of the O(N²) re-evaluation of :mod:`~auv_gym.planning.reference`. While
acceptances are frequent, attempts run one at a time in scalar Python (no NumPy call per
move); once they are rare, a batch of upcoming attempts is evaluated at once against the
unchanged state: every attempt before the first acceptance is a rejection, so this is the
same chain, move for move, as the sequential algorithm given the same random numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from auv_gym.fields import UncertaintyField
from auv_gym.planning.chain import ChainResult, Constraints, Cooling, Proposer, as_path
from auv_gym.planning.mission import AnnealingSchedule
from auv_gym.planning.objective import FloatArray

#: Batched evaluation: batch size ~ BATCH_FACTOR / (acceptance rate of the previous level),
#: at most BATCH_MAX, used once it reaches BATCH_MIN (break-even of a scalar attempt against
#: one NumPy batch; speed only, the chain is the same either way).
BATCH_FACTOR = 2.0
BATCH_MIN = 48
BATCH_MAX = 4096


@dataclass
class _Arrays:
    """NumPy copies of :class:`ChainState` for batched moves: ``x``, ``y``, ``rv``,
    ``cover`` ``(N,)``, ``alive0`` ``(N,)`` (1.0 where ``cover == 0``), ``close`` ``(N, N)``."""

    x: FloatArray
    y: FloatArray
    rv: FloatArray
    cover: NDArray[np.int64]
    alive0: FloatArray
    close: NDArray[np.int64]


class ChainState:
    """The state of one chain, kept for O(N) moves (eq. 1–2).

    Python lists (scalar moves are faster on them than on arrays): ``xs``, ``ys`` ``(N,)``
    the points; ``rv`` ``(N,)`` their ``R(p_i)``; ``close`` ``(N, N)`` whether
    ``|p_i - p_j| <= D_R`` (``i != j``); ``cover`` ``(N,)`` the number of *earlier* points
    within ``D_R`` (point ``i`` counts in eq. 1 iff ``cover[i] == 0``); ``value`` is
    ``R_tot``; ``best_value``, ``best_xs``, ``best_ys`` the best state seen (the initial
    one included). NumPy copies for batched moves are made on first use, then kept in step.
    """

    def __init__(
        self, field: UncertaintyField, initial: FloatArray, d_r: float, within_bounds: bool
    ) -> None:
        self._r = field.scalar_function()
        self._r_batch = field.vector_function(assume_inside=within_bounds)
        self.dr2 = d_r * d_r
        self.n = n = initial.shape[0]
        self.xs: list[float] = initial[:, 0].tolist()
        self.ys: list[float] = initial[:, 1].tolist()
        xs, ys, dr2 = self.xs, self.ys, self.dr2
        self.rv: list[float] = [self._r(a, b) for a, b in zip(xs, ys, strict=True)]
        self.close = [
            [i != j and (xs[i] - xs[j]) ** 2 + (ys[i] - ys[j]) ** 2 <= dr2 for j in range(n)]
            for i in range(n)
        ]
        self.cover = [sum(self.close[i][:i]) for i in range(n)]
        self.value = sum(r for r, c in zip(self.rv, self.cover, strict=True) if c == 0)
        self.best_value, self.best_xs, self.best_ys = self.value, xs.copy(), ys.copy()
        self._arrays: _Arrays | None = None
        self._index = np.arange(n)

    def delta(self, i: int, px: float, py: float) -> tuple[float, float, int]:
        """Moving point ``i`` to ``(px, py)``: the change of ``R_tot``, the new ``R(p_i)``
        and the new ``cover[i]``, in O(N)."""
        xs, ys, rv, cover, dr2 = self.xs, self.ys, self.rv, self.cover, self.dr2
        rn = self._r(px, py)
        ci = 0
        for k in range(i):
            dx, dy = px - xs[k], py - ys[k]
            if dx * dx + dy * dy <= dr2:
                ci += 1
        d = (rn if ci == 0 else 0.0) - (rv[i] if cover[i] == 0 else 0.0)
        row = self.close[i]
        for j in range(i + 1, self.n):
            dx, dy = px - xs[j], py - ys[j]
            c_new = dx * dx + dy * dy <= dr2
            if c_new != row[j]:
                if c_new:
                    if cover[j] == 0:
                        d -= rv[j]
                elif cover[j] == 1:
                    d += rv[j]
        return d, rn, ci

    def accept(self, i: int, px: float, py: float, rn: float, ci: int, d: float) -> None:
        """Move point ``i`` to ``(px, py)`` with the results ``d, rn, ci`` of :meth:`delta`."""
        xs, ys, close, cover, dr2 = self.xs, self.ys, self.close, self.cover, self.dr2
        xs[i], ys[i], self.rv[i], cover[i] = px, py, rn, ci
        row = close[i]
        for j in range(self.n):
            if j == i:
                continue
            dx, dy = px - xs[j], py - ys[j]
            c_new = dx * dx + dy * dy <= dr2
            if c_new != row[j]:
                row[j] = c_new
                close[j][i] = c_new
                if j > i:
                    cover[j] += 1 if c_new else -1
        self.value += d
        if self.value > self.best_value:
            self.best_value, self.best_xs, self.best_ys = self.value, xs.copy(), ys.copy()
        if self._arrays is not None:
            a = self._arrays
            a.x[i], a.y[i], a.rv[i] = px, py, rn
            a.close[i, :] = row
            a.close[:, i] = row
            a.cover[:] = cover
            np.equal(a.cover, 0, out=a.alive0, casting="unsafe")

    @property
    def arrays(self) -> _Arrays:
        """The NumPy copies of the state (made on first use)."""
        if self._arrays is None:
            cover = np.array(self.cover)
            self._arrays = _Arrays(
                x=np.array(self.xs),
                y=np.array(self.ys),
                rv=np.array(self.rv),
                cover=cover,
                alive0=(cover == 0).astype(np.float64),
                close=np.array(self.close, dtype=np.int64),
            )
        return self._arrays

    def delta_batch(self, ia: NDArray[np.intp], px: FloatArray, py: FloatArray) -> FloatArray:
        """``(B,)``: :meth:`delta`'s change of ``R_tot`` for ``(B,)`` moves of the current state."""
        a = self.arrays
        rn = self._r_batch(px, py)
        cn = (px[:, None] - a.x) ** 2 + (py[:, None] - a.y) ** 2 <= self.dr2  # (B, N)
        cn[np.arange(ia.size), ia] = False
        earlier = self._index < ia[:, None]
        ci = np.count_nonzero(cn & earlier, axis=1)
        d = np.where(ci == 0, rn, 0.0) - (a.alive0 * a.rv)[ia]
        chg = (cn - a.close[ia]) * ~earlier  # j > i only (the j = i entry is 0 - 0)
        d += (((a.cover + chg) == 0) - a.alive0) @ a.rv
        return np.asarray(d)


def _scalar_attempt(state: ChainState, moves: Proposer, cool: Cooling) -> None:
    """One attempt: a feasible move, accepted when ``exp(Delta R_tot / tau) > U[0, 1)``."""
    i, px, py, u = moves.move(state.xs, state.ys, cool.std)
    d, rn, ci = state.delta(i, px, py)
    accepted = d >= 0.0 or math.exp(d / cool.tau) > u
    if accepted:
        state.accept(i, px, py, rn, ci, d)
    cool.count(1, accepted)


def _batched_attempts(state: ChainState, moves: Proposer, cool: Cooling, size: int) -> int:
    """Up to ``size`` attempts at once, up to and including the first acceptance; returns
    how many were made. All but the last are rejections of the same state, so this is the
    sequential chain exactly."""
    a = state.arrays
    batch = moves.peek(a.x, a.y, cool.std, size)
    d = state.delta_batch(batch.ia, batch.px, batch.py)
    hits = np.flatnonzero((d >= 0.0) | (np.exp(np.minimum(d, 0.0) / cool.tau) > batch.uniforms))
    m = int(hits[0]) + 1 if hits.size else int(batch.ia.size)
    moves.consume(batch, m)
    if hits.size:
        i, px, py = int(batch.ia[m - 1]), float(batch.px[m - 1]), float(batch.py[m - 1])
        dd, rn, ci = state.delta(i, px, py)
        state.accept(i, px, py, rn, ci, dd)
    cool.count(m, bool(hits.size))
    return m


def anneal(
    field: UncertaintyField,
    initial: FloatArray,
    d_r: float,
    v_r: float,
    schedule: AnnealingSchedule,
    seed: np.random.SeedSequence,
    *,
    adaptive: bool = False,
    within_bounds: bool = True,
    allow_land: bool = True,
    progress: bool = False,
    desc: str = "annealing",
) -> ChainResult:
    """One chain of Algorithm 1 from the feasible ``initial`` ``(N, 2)``, energy ``-R_tot``.

    Levels and step sizes follow :class:`~auv_gym.planning.chain.Cooling` (``adaptive``:
    adapted steps, stop when frozen); moves and constraints
    :class:`~auv_gym.planning.chain.Proposer`. Returns the final and the best state.
    """
    if initial.shape[0] < 3:
        return ChainResult.unmoved(initial)
    state = ChainState(field, initial, d_r, within_bounds)
    moves = Proposer(seed, initial.shape[0], Constraints(field, v_r, within_bounds, allow_land))
    cool = Cooling(schedule, v_r, adaptive, progress, desc)
    batched, rate, cap = 0, -1.0, 0
    while limit := cool.begin_attempt(-state.value):
        if cool.rate != rate:  # batch size for the previous level's acceptance rate
            rate = cool.rate
            cap = min(BATCH_MAX, int(math.ceil(BATCH_FACTOR / max(rate, 1e-6))))
        if cap >= BATCH_MIN and limit >= BATCH_MIN:
            batched += _batched_attempts(state, moves, cool, min(limit, cap))
        else:
            _scalar_attempt(state, moves, cool)
    history = cool.close(-state.value)
    return ChainResult(
        as_path(state.xs, state.ys, initial),
        history,
        cool.attempts,
        moves.proposals,
        batched,
        as_path(state.best_xs, state.best_ys, initial),
    )
