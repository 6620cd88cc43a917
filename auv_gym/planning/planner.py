""":func:`plan_waypoints`: validate the problem once, then run the chosen method."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from auv_gym.fields import UncertaintyField
from auv_gym.planning.anneal import anneal
from auv_gym.planning.chain import ChainResult
from auv_gym.planning.constructive import (
    default_endpoints,
    greedy_waypoints,
    random_feasible_mission,
    repair_initial_guess,
    straight_initial_guess,
)
from auv_gym.planning.mission import AnnealingHistory, AnnealingSchedule, Mission
from auv_gym.planning.objective import (
    PAPER_D_R,
    PAPER_N,
    PAPER_V_R,
    FloatArray,
    check_problem,
    constraint_violations,
    total_reduction,
)
from auv_gym.planning.reference import anneal_reference
from auv_gym.validation import check_bool, check_choice, check_int

Method = Literal["paper", "adaptive", "greedy", "random"]
METHODS: tuple[str, ...] = ("paper", "adaptive", "greedy", "random")
#: Randomisation of the greedy initial guesses of chains 2.. of the ``"adaptive"`` method.
ADAPTIVE_GREEDY_ALPHA = 0.5
#: Default number of chains of the ``"adaptive"`` method.
ADAPTIVE_CHAINS = 8
#: Default number of random feasible missions of the ``"random"`` baseline.
RANDOM_RESTARTS = 200

#: What a method returns: the path ``(n, 2)``, the annealing history (or ``None``), info.
_Planned = tuple[FloatArray, AnnealingHistory | None, dict[str, Any]]


@dataclass(frozen=True)
class _Problem:
    """A validated planning problem (the arguments of :func:`plan_waypoints`)."""

    field: UncertaintyField
    start: FloatArray
    end: FloatArray
    n: int
    d_r: float
    v_r: float
    method: str
    schedule: AnnealingSchedule
    seed: int
    chains: int
    restarts: int
    initial: ArrayLike | None
    within_bounds: bool
    allow_land: bool
    incremental: bool
    progress: bool

    def value(self, p: FloatArray) -> float:
        return float(total_reduction(self.field, p, self.d_r))

    def greedy(self, rng: np.random.Generator | None = None, alpha: float = 0.0) -> FloatArray:
        f, s, e = self.field, self.start, self.end
        return greedy_waypoints(
            f, s, e, self.n, self.d_r, self.v_r, allow_land=self.allow_land, rng=rng, alpha=alpha
        )

    def check_initial(self, p: FloatArray) -> None:
        """``ValueError`` unless ``p`` is a feasible ``(n, 2)`` start for a chain."""
        if p.shape != (self.n, 2):
            raise ValueError(f"initial must have shape (n, 2) = {(self.n, 2)}; got {p.shape}")
        bad = constraint_violations(p, self.start, self.end, self.v_r)
        if self.within_bounds and not self.field.contains(p[1:-1]).all():
            bad.append("interior points outside the field's grid (within_bounds=True)")
        if not self.allow_land and self.field.land_at(p[1:-1]).any():
            bad.append("interior points on land (allow_land=False); pass an initial guess off land")
        if bad:
            raise ValueError("initial guess is not feasible: " + "; ".join(bad))

    def mission(
        self,
        path: FloatArray,
        history: AnnealingHistory | None,
        info: dict[str, Any],
        t_start: float,
        c_start: float,
    ) -> Mission:
        """The :class:`Mission` of a planned ``path``, with the time since ``t_start``
        (``perf_counter``) and ``c_start`` (``process_time``) in its info."""
        bad = constraint_violations(path, self.start, self.end, self.v_r)
        if not self.allow_land and self.field.land_at(path[1:-1]).any():
            bad.append("interior points on land (allow_land=False)")  # pragma: no cover
        if bad:  # pragma: no cover - the planners construct feasible paths
            raise RuntimeError(f"planner {self.method!r} produced an infeasible path: {bad}")
        info = dict(
            info,
            seconds=time.perf_counter() - t_start,
            cpu_seconds=time.process_time() - c_start,
            allow_land=self.allow_land,
            within_bounds=self.within_bounds,
        )
        return Mission(
            path,
            self.value(path),
            d_r=self.d_r,
            v_r=self.v_r,
            method=self.method,
            seed=self.seed,
            field_name=self.field.name,
            history=history,
            info=info,
        )

    def run_chain(
        self, p0: FloatArray, seed: np.random.SeedSequence, adaptive: bool, desc: str
    ) -> ChainResult:
        """One annealing chain from ``p0``: incremental, or the full re-evaluation reference."""
        self.check_initial(p0)
        run = anneal if self.incremental else anneal_reference
        return run(
            self.field,
            p0,
            self.d_r,
            self.v_r,
            self.schedule,
            seed,
            adaptive=adaptive,
            within_bounds=self.within_bounds,
            allow_land=self.allow_land,
            progress=self.progress,
            desc=desc,
        )


def _plan_greedy(pb: _Problem) -> _Planned:
    return pb.greedy(), None, {}


def _plan_random(pb: _Problem) -> _Planned:
    rng = np.random.default_rng(np.random.SeedSequence(pb.seed))
    bounds = pb.field.bounds if pb.within_bounds else None
    land = None if pb.allow_land else pb.field.land_at
    cands = np.stack(
        [
            random_feasible_mission(pb.start, pb.end, pb.n, pb.v_r, rng, bounds=bounds, land=land)
            for _ in range(pb.restarts)
        ]
    )
    vals = total_reduction(pb.field, cands, pb.d_r)
    best = int(np.argmax(vals))
    return cands[best], None, {"restarts": pb.restarts, "mean_random": float(np.mean(vals))}


def _paper_initial(pb: _Problem) -> tuple[FloatArray, int]:
    """Algorithm 1's guess (or the given one) and how many of its points were repaired."""
    if pb.initial is not None:
        return np.array(pb.initial, dtype=np.float64), 0
    p0 = straight_initial_guess(pb.start, pb.end, pb.n, pb.v_r)
    if pb.allow_land and not pb.within_bounds:
        return p0, 0
    fixed = repair_initial_guess(
        pb.field, p0, pb.v_r, within_bounds=pb.within_bounds, allow_land=pb.allow_land
    )
    return fixed, int(np.count_nonzero(np.any(fixed != p0, axis=1)))


def _plan_paper(pb: _Problem) -> _Planned:
    p0, repaired = _paper_initial(pb)
    res = pb.run_chain(p0, np.random.SeedSequence(pb.seed), False, "SA (paper)")
    info = {
        "repaired_initial_points": repaired,
        "attempts": res.attempts,
        "proposals": res.proposals,
        "batched_attempts": res.batched_attempts,
        "schedule": asdict(pb.schedule),
        # Algorithm 1 returns its final state; the best state the chain visited is
        # reported beside it (not returned), for comparison.
        "best_seen_reduction": pb.value(res.best),
        "best_seen_waypoints": res.best.tolist(),
    }
    return res.waypoints, res.history, info


def _plan_adaptive(pb: _Problem) -> _Planned:
    """Chain 0 from the greedy path, the others from randomised greedy ones; best kept."""
    seeds = np.random.SeedSequence(pb.seed).spawn(pb.chains + 1)
    rng = np.random.default_rng(seeds[-1])
    results: list[ChainResult] = []
    for c in range(pb.chains):
        p0 = pb.greedy() if c == 0 else pb.greedy(rng, ADAPTIVE_GREEDY_ALPHA)
        results.append(pb.run_chain(p0, seeds[c], True, f"SA (adaptive {c + 1}/{pb.chains})"))
    values = [pb.value(r.best) for r in results]
    best = int(np.argmax(values))
    info = {
        "attempts": sum(r.attempts for r in results),
        "chain_values": values,  # best state seen by each chain
        "chain_final_values": [pb.value(r.waypoints) for r in results],
        "best_chain": best,
        "chains": pb.chains,
        "schedule": asdict(pb.schedule),
    }
    return results[best].best, results[best].history, info


_PLANNERS: dict[str, Callable[[_Problem], _Planned]] = {
    "paper": _plan_paper,
    "adaptive": _plan_adaptive,
    "greedy": _plan_greedy,
    "random": _plan_random,
}


def _resolve_seed(seed: int | None) -> int:
    if seed is None:
        return int(np.random.SeedSequence().entropy) % (2**63)  # type: ignore[arg-type]
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer or None; got {seed!r}")
    return int(seed)


def _problem(
    field: UncertaintyField,
    start: ArrayLike | None,
    end: ArrayLike | None,
    method: str,
    schedule: AnnealingSchedule | None,
    seed: int | None,
    **kw: Any,
) -> _Problem:
    """Validate the arguments of :func:`plan_waypoints` (``kw``: the others, by name)."""
    check_choice("method", method, METHODS)
    if start is None or end is None:
        ds, de = default_endpoints(field)
        start = ds if start is None else start
        end = de if end is None else end
    s, e = check_problem(start, end, kw["n"], kw["d_r"], kw["v_r"])
    if schedule is None:
        schedule = (
            AnnealingSchedule.adaptive() if method == "adaptive" else AnnealingSchedule.paper()
        )
    if not isinstance(schedule, AnnealingSchedule):
        raise ValueError(f"schedule must be an AnnealingSchedule; got {type(schedule).__name__}")
    # The checked values as Python numbers (NumPy scalars in, a JSON-ready mission out).
    kw["n"], kw["d_r"], kw["v_r"] = int(kw["n"]), float(kw["d_r"]), float(kw["v_r"])
    kw["chains"] = check_int("chains", kw["chains"], 1)
    kw["restarts"] = check_int("restarts", kw["restarts"], 1)
    for flag in ("within_bounds", "allow_land", "incremental", "progress"):
        kw[flag] = check_bool(flag, kw[flag])
    return _Problem(field, s, e, method=method, schedule=schedule, seed=_resolve_seed(seed), **kw)


def plan_waypoints(
    field: UncertaintyField,
    start: ArrayLike | None = None,
    end: ArrayLike | None = None,
    n: int = PAPER_N,
    d_r: float = PAPER_D_R,
    v_r: float = PAPER_V_R,
    schedule: AnnealingSchedule | None = None,
    seed: int | None = None,
    method: Method = "paper",
    *,
    chains: int = ADAPTIVE_CHAINS,
    restarts: int = RANDOM_RESTARTS,
    initial: ArrayLike | None = None,
    within_bounds: bool = True,
    allow_land: bool = True,
    incremental: bool = True,
    progress: bool = False,
) -> Mission:
    """Plan ``n`` waypoints from ``start`` to ``end`` maximising ``R_tot`` (eq. 1) s.t. eq. 6–8.

    Parameters
    ----------
    field:
        The uncertainty-reduction field ``R``.
    start, end:
        ``(2,)`` (lon, lat) of ``p_1`` and ``p_N``; ``None`` takes :func:`default_endpoints`
        of ``field`` (the coastal points of the default field).
    n, d_r, v_r:
        ``N``, ``D_R``, ``V_R`` (paper: 15, 0.3, 2 degrees).
    schedule:
        Cooling schedule; default :meth:`AnnealingSchedule.paper`
        (:meth:`AnnealingSchedule.adaptive` for ``method="adaptive"``).
    seed:
        Seed of every random draw (``None``: fresh entropy, recorded in the mission).
    method:
        ``"paper"`` (Algorithm 1), ``"adaptive"`` (stronger: ``chains`` adaptive-step
        chains, best kept), ``"greedy"`` or ``"random"`` (baselines; ``restarts`` random
        feasible missions). See :mod:`auv_gym.planning`.
    initial:
        ``(n, 2)`` feasible initial guess for ``"paper"`` (default: evenly spaced on the
        segment, Algorithm 1, with points that break ``allow_land=False`` or
        ``within_bounds`` moved to the nearest admissible grid node by
        :func:`repair_initial_guess`; a given ``initial`` is not repaired).
    within_bounds:
        Keep interior points inside the field's grid box (default ``True``).
    allow_land:
        Interior points may lie over land (default ``True``, as in the paper); ``False``
        rejects moves onto land nodes (a given ``initial`` must then be off land; the
        default guess is repaired).
    incremental:
        ``False`` re-evaluates ``R_tot`` in full (O(N²)) at every attempt, sequentially: the
        reference implementation of the same chain (:mod:`auv_gym.planning.reference`).
    progress:
        Show a progress bar over temperature levels.

    Raises ``ValueError`` for bad arguments and for infeasible problems
    (``|end - start| >= (n - 1) V_R``).
    """
    pb = _problem(
        field,
        start,
        end,
        method,
        schedule,
        seed,
        n=n,
        d_r=d_r,
        v_r=v_r,
        chains=chains,
        restarts=restarts,
        initial=initial,
        within_bounds=within_bounds,
        allow_land=allow_land,
        incremental=incremental,
        progress=progress,
    )
    t_start, c_start = time.perf_counter(), time.process_time()
    path, history, info = _PLANNERS[method](pb)
    return pb.mission(path, history, info, t_start, c_start)
