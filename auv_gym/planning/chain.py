"""Parts every annealing chain shares: random streams, moves and their constraints, the
cooling levels of Algorithm 1 and the chain's result (docs/MODEL.md §1).

:mod:`~auv_gym.planning.anneal` (incremental ``R_tot``) and
:mod:`~auv_gym.planning.reference` (full re-evaluation) run the same chain from these
parts: the same random numbers, the same feasibility tests and the same level bookkeeping.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auv_gym.fields import UncertaintyField
from auv_gym.planning.mission import AnnealingHistory, AnnealingSchedule
from auv_gym.planning.objective import FloatArray
from auv_gym.validation import require_extra

#: Acceptance rate the ``"adaptive"`` method steers each chain's step size towards.
ADAPTIVE_TARGET_ACCEPTANCE = 0.3
#: Smallest step of the ``"adaptive"`` method, as a fraction of ``schedule.step_std``.
ADAPTIVE_STEP_FLOOR = 0.01
#: The ``"adaptive"`` method stops a chain after ADAPTIVE_FREEZE_LEVELS consecutive
#: temperature levels with acceptance rate below ADAPTIVE_FREEZE_RATE (it is frozen; the
#: paper's method always runs down to t_min).
ADAPTIVE_FREEZE_LEVELS = 10
ADAPTIVE_FREEZE_RATE = 0.05
#: Consecutive infeasible proposals after which a move is declared impossible.
MAX_REDRAWS = 100_000


class RandomStream:
    """Pre-drawn random numbers with a cursor ``pos``, from a Generator of their own.

    ``draw(k)`` returns a list of ``(k,)`` arrays. Numbers are drawn in whole blocks of
    ``block``, so the sequence does not depend on how far ahead a batch peeks: scalar,
    batched and reference runs consume identical numbers.
    """

    def __init__(self, draw: Callable[[int], list[NDArray[Any]]], block: int = 1 << 15) -> None:
        self._draw = draw
        self._block = block
        # A one-number draw gives the arrays their dtypes (and advances the generator).
        self.arrays: list[NDArray[Any]] = [a[:0] for a in draw(1)]
        self._lists: list[list[Any]] | None = None
        self.pos = 0
        self.size = 0
        self._drawn = 0

    @property
    def consumed(self) -> int:
        """Numbers consumed so far (drawn in blocks minus those still ahead of the cursor)."""
        return self._drawn - (self.size - self.pos)

    @property
    def lists(self) -> list[list[Any]]:
        """The arrays as Python lists (built on first use per block: scalar indexing)."""
        if self._lists is None:
            self._lists = [a.tolist() for a in self.arrays]
        return self._lists

    def ensure(self, k: int) -> None:
        """Make at least ``k`` numbers available from the cursor."""
        if self.size - self.pos >= k:
            return
        blocks = -(-(k - (self.size - self.pos)) // self._block)
        new = [self._draw(self._block) for _ in range(blocks)]
        self._drawn += blocks * self._block
        self.arrays = [
            np.concatenate([a[self.pos :], *(b[j] for b in new)]) for j, a in enumerate(self.arrays)
        ]
        self._lists = None
        self.size = int(self.arrays[0].shape[0])
        self.pos = 0


class Constraints:
    """Feasibility of moving interior point ``i`` to ``(px, py)`` (eq. 6 and the options).

    Both steps next to ``p_i`` must be shorter than ``V_R``, kept strictly inside by a
    1e-12 relative margin so that the exact check of eq. 6 on the result (in norms, not
    squares) never disagrees by rounding; ``within_bounds`` keeps the point in the field's
    box and ``allow_land=False`` off land.
    """

    def __init__(
        self, field: UncertaintyField, v_r: float, within_bounds: bool, allow_land: bool
    ) -> None:
        self.field = field
        self.vr2 = (v_r * (1.0 - 1e-12)) ** 2
        self.bounds = field.bounds
        self.within_bounds = within_bounds
        self.allow_land = allow_land
        self._land = field.scalar_land_function()
        self.ok = self._scalar_test()

    def _scalar_test(self) -> Callable[[list[float], list[float], int, float, float], bool]:
        """``ok(xs, ys, i, px, py)``: the test of one move against the points ``xs``, ``ys``
        (a function of constants only, for the scalar loop's speed)."""
        vr2, within, allow_land, land = self.vr2, self.within_bounds, self.allow_land, self._land
        x0, x1, y0, y1 = self.bounds

        def ok(xs: list[float], ys: list[float], i: int, px: float, py: float) -> bool:
            dx, dy = px - xs[i - 1], py - ys[i - 1]
            if dx * dx + dy * dy >= vr2:
                return False
            dx, dy = xs[i + 1] - px, ys[i + 1] - py
            if dx * dx + dy * dy >= vr2:
                return False
            if within and not (x0 <= px <= x1 and y0 <= py <= y1):
                return False
            return allow_land or not land(px, py)

        return ok

    def ok_batch(
        self, X: FloatArray, Y: FloatArray, ia: NDArray[np.intp], px: FloatArray, py: FloatArray
    ) -> NDArray[np.bool_]:
        """``(B,)``: ``ok`` for ``(B,)`` moves ``(ia, px, py)`` against points ``(N,)``."""
        vr2 = self.vr2
        ok = ((px - X[ia - 1]) ** 2 + (py - Y[ia - 1]) ** 2 < vr2) & (
            (X[ia + 1] - px) ** 2 + (Y[ia + 1] - py) ** 2 < vr2
        )
        if self.within_bounds:
            x0, x1, y0, y1 = self.bounds
            ok &= (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
        if not self.allow_land:
            ok &= ~self.field.land_at(np.stack([px, py], axis=-1))
        return ok


def _too_tight(proposals: int) -> RuntimeError:
    return RuntimeError(f"no feasible move in {proposals} proposals; the problem is too tight")


@dataclass
class Batch:
    """Feasible upcoming moves ``(ia, px, py)``, ``(B,)`` each, at stream offsets ``offset``."""

    ia: NDArray[np.intp]
    px: FloatArray
    py: FloatArray
    offset: NDArray[np.intp]
    uniforms: FloatArray


class Proposer:
    """Moves of Algorithm 1: an interior index ``i ~ U{2..N-1}`` and ``p_i + std N(0, I)``,
    re-drawn until :class:`Constraints` hold (re-draws are not attempts), and the
    ``U[0, 1)`` of the acceptance test. Two streams spawned from ``seed``."""

    def __init__(self, seed: np.random.SeedSequence, n: int, constraints: Constraints) -> None:
        rng_prop, rng_u = (np.random.default_rng(s) for s in seed.spawn(2))
        self.props = RandomStream(
            lambda k: [
                rng_prop.integers(1, n - 1, size=k),
                rng_prop.standard_normal(k),
                rng_prop.standard_normal(k),
            ]
        )
        self.unif = RandomStream(lambda k: [rng_u.random(k)])
        self.constraints = constraints
        self.feasible_rate = 1.0  # of the last batch: sizes the next one

    @property
    def proposals(self) -> int:
        """Moves proposed so far, feasible or not."""
        return self.props.consumed

    def move(self, xs: list[float], ys: list[float], std: float) -> tuple[int, float, float, float]:
        """The next feasible move ``(i, px, py)`` of point ``i`` of ``xs``, ``ys``, and the
        next uniform ``u`` of its acceptance test."""
        props, ok = self.props, self.constraints.ok
        for _ in range(MAX_REDRAWS + 1):
            if props.pos >= props.size:
                props.ensure(1)
            k = props.pos
            props.pos += 1
            idx, nx, ny = props.lists
            i = idx[k]
            px = xs[i] + std * nx[k]
            py = ys[i] + std * ny[k]
            if ok(xs, ys, i, px, py):
                unif = self.unif
                if unif.pos >= unif.size:
                    unif.ensure(1)
                u: float = unif.lists[0][unif.pos]
                unif.pos += 1
                return i, px, py, u
        raise _too_tight(MAX_REDRAWS + 1)

    def peek(self, X: FloatArray, Y: FloatArray, std: float, size: int) -> Batch:
        """Up to ``size`` upcoming feasible moves against points ``X``, ``Y`` ``(N,)``, and
        as many upcoming uniforms, without consuming them (see :meth:`consume`).

        Proposals are examined in chunks sized by the last feasible rate; chunks without a
        feasible move are consumed (they are re-draws, not attempts).
        """
        props, infeasible = self.props, 0
        while True:
            chunk = int(size / max(self.feasible_rate, 0.05) * 1.2) + 8
            props.ensure(chunk)
            sl = slice(props.pos, props.pos + chunk)
            ia = props.arrays[0][sl]
            px = X[ia] + std * props.arrays[1][sl]
            py = Y[ia] + std * props.arrays[2][sl]
            ok = self.constraints.ok_batch(X, Y, ia, px, py)
            self.feasible_rate = max(np.count_nonzero(ok) / ok.size, 1e-3)
            fpos = np.flatnonzero(ok)[:size]
            if fpos.size:
                break
            infeasible += chunk
            if infeasible > MAX_REDRAWS:
                raise _too_tight(infeasible)
            props.pos += chunk
        self.unif.ensure(fpos.size)
        u = self.unif.arrays[0][self.unif.pos : self.unif.pos + fpos.size]
        return Batch(ia[fpos], px[fpos], py[fpos], fpos, u)

    def consume(self, batch: Batch, m: int) -> None:
        """Consume the proposals up to the ``m``-th move of ``batch`` and ``m`` uniforms."""
        self.props.pos += int(batch.offset[m - 1]) + 1
        self.unif.pos += m


class Cooling:
    """The temperature levels of Algorithm 1 and their record.

    Algorithm 1's counters: each attempt first adds one to ``n_attempts``; when
    ``n_attempts >= max_attempts`` or ``n_success >= max_successes`` the level ends (its
    record is appended to :attr:`history`), ``tau <- cooling tau`` and both counters
    restart at 1 (the current attempt). The chain runs while ``tau >= t_min``; the attempt
    that crosses below ``t_min`` still runs (one attempt at the last level). ``adaptive``
    adapts ``std`` per level towards :data:`ADAPTIVE_TARGET_ACCEPTANCE` (between
    ``step_std / 100`` and ``max(step_std, V_R / 2)``) and freezes the chain after
    :data:`ADAPTIVE_FREEZE_LEVELS` levels below :data:`ADAPTIVE_FREEZE_RATE` acceptance.
    """

    def __init__(
        self,
        schedule: AnnealingSchedule,
        v_r: float,
        adaptive: bool,
        progress: bool = False,
        desc: str = "annealing",
    ) -> None:
        self.schedule = schedule
        self.t_min = schedule.t_min
        self.max_attempts = schedule.max_attempts
        self.max_successes = schedule.max_successes
        self.adaptive = adaptive
        self.tau = schedule.t0
        self.std = schedule.step_std
        self._std_min = schedule.step_std * ADAPTIVE_STEP_FLOOR
        self._std_max = max(schedule.step_std, 0.5 * v_r)
        self.n_attempts = self.n_success = 0
        self.level_attempts = self.level_accepted = 0
        self.attempts = 0  # all levels
        self.rate = 1.0  # acceptance rate of the previous level
        self.frozen = False
        self._cold_levels = 0
        self.history = AnnealingHistory([], [], [], [], [])
        self._bar: Any = None
        if progress:
            tqdm = require_extra("tqdm.auto", "learn", "the planner's progress bar").tqdm
            self._bar = tqdm(total=schedule.n_levels, desc=desc, mininterval=0.5, leave=False)

    def begin_attempt(self, energy: float) -> int:
        """Count the next attempt, first ending the level if it is full; ``energy`` is the
        chain's ``-R_tot`` now. Returns how many attempts, this one included, may run
        before the level can end (1 below ``t_min``); 0 when the chain is over (no attempt
        is then made)."""
        if self.frozen or self.tau < self.t_min:
            return 0
        self.n_attempts += 1
        if self.n_attempts >= self.max_attempts or self.n_success >= self.max_successes:
            self._next_level(energy)
            if self.frozen:
                return 0
        return self.max_attempts - self.n_attempts if self.tau >= self.t_min else 1

    def count(self, attempts: int, accepted: bool) -> None:
        """Record ``attempts >= 1`` attempts from this one on, all rejected but the last
        (accepted if ``accepted``); the first was counted by :meth:`begin_attempt`."""
        self.n_attempts += attempts - 1
        self.level_attempts += attempts
        self.attempts += attempts
        if accepted:
            self.n_success += 1
            self.level_accepted += 1

    def close(self, energy: float) -> AnnealingHistory:
        """Record the last level (unless frozen, where it is recorded) and return the history."""
        if not self.frozen:
            self._record(energy)
        if self._bar is not None:
            self._bar.close()
        return self.history

    def _record(self, energy: float) -> None:
        h, att = self.history, self.level_attempts
        h.temperature.append(self.tau)
        h.energy.append(energy)
        h.acceptance.append(self.level_accepted / att if att else 0.0)
        h.attempts.append(att)
        h.step_std.append(self.std)

    def _next_level(self, energy: float) -> None:
        self._record(energy)
        att = self.level_attempts
        self.rate = self.level_accepted / att if att else 1.0
        self._cold_levels = self._cold_levels + 1 if self.rate < ADAPTIVE_FREEZE_RATE else 0
        if self.adaptive and self._cold_levels >= ADAPTIVE_FREEZE_LEVELS:
            self.frozen = True
            return
        if self.adaptive:
            step = self.std * math.exp(2.0 * (self.rate - ADAPTIVE_TARGET_ACCEPTANCE))
            self.std = min(max(step, self._std_min), self._std_max)
        self.tau *= self.schedule.cooling
        self.n_attempts = self.n_success = 1
        self.level_attempts = self.level_accepted = 0
        if self._bar is not None:
            self._bar.update(1)


@dataclass
class ChainResult:
    """One chain: its final state ``waypoints`` and the best state it visited ``best``,
    ``(N, 2)`` each, its history and counts (attempts, proposals, batched attempts)."""

    waypoints: FloatArray
    history: AnnealingHistory
    attempts: int
    proposals: int
    batched_attempts: int
    best: FloatArray

    @classmethod
    def unmoved(cls, initial: FloatArray) -> ChainResult:
        """A chain without interior points (``N < 3``): nothing to move."""
        return cls(initial.copy(), AnnealingHistory([], [], [], [], []), 0, 0, 0, initial.copy())


def as_path(xs: list[float], ys: list[float], initial: FloatArray) -> FloatArray:
    """``(N, 2)`` from the chain's coordinates, the endpoints exactly those of ``initial``."""
    out = np.column_stack([xs, ys])
    out[0], out[-1] = initial[0], initial[-1]
    return out
