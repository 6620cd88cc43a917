"""One first episode per sub-environment of the native vector env, with common random numbers.

:func:`run_batch` runs ``missions[i]`` with ``seeds[i]`` in sub-environment ``i`` of one
:class:`auv_gym.envs.vector.AUVWaypointVectorEnv` and counts each sub-environment up to
the end of its *first* episode only; its NEXT_STEP autoreset afterwards is ignored (its
actions are 0 and its rewards are not added). Each seed fixes, through the env's fixed
draw order, the start heading, the current placement and the whole noise sequence, so two
predictors run on the same seeds see the same current and the same Wiener increments.
Shared by :func:`auv_gym.benchmark.evaluate` and ``baselines.evaluation.evaluate``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, NamedTuple, Protocol

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.envs.common import REASON_LOST, REASON_TIME, PlacementTuple


class Predictor(Protocol):
    """SB3's ``predict`` protocol (``stable_baselines3.PPO`` and ``HJBAgent`` both have it)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]: ...


@dataclass
class BatchMetrics:
    """Per-episode arrays of one batch (each ``(N,)``; ``leg_end`` is ``(N, max legs)``).

    ``leg_end[i, k]``: the time leg ``k`` was completed, 0 for targets already reached at
    reset, NaN if not reached. Fields are also read by name (``metrics["time"]``).
    """

    time: np.ndarray
    cost_time: np.ndarray
    cost_control: np.ndarray
    cost_boundary: np.ndarray
    reached: np.ndarray
    lost: np.ndarray
    truncated: np.ndarray
    leg_end: np.ndarray

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in {f.name for f in fields(self)} | {"cost"}:
            raise KeyError(key)
        return getattr(self, key)

    @property
    def cost(self) -> np.ndarray:
        """Mission cost per episode, ``cost_time + cost_control + cost_boundary``."""
        return self.cost_time + self.cost_control + self.cost_boundary

    @classmethod
    def zeros(cls, n: int, max_legs: int) -> BatchMetrics:
        return cls(
            time=np.zeros(n),
            cost_time=np.zeros(n),
            cost_control=np.zeros(n),
            cost_boundary=np.zeros(n),
            reached=np.zeros(n, dtype=np.int64),
            lost=np.zeros(n, dtype=bool),
            truncated=np.zeros(n, dtype=bool),
            leg_end=np.full((n, max_legs), np.nan),
        )


#: Trajectories kept for the figures: every ``TRAJECTORY_STRIDE``-th step of episode 0.
TRAJECTORY_STRIDE = 10

Placements = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class BatchRun(NamedTuple):
    """:func:`run_batch`'s result: per-episode metrics, tracked trajectories, placements.

    ``tracks[i]``: ``(T, 3)`` ``x, y, heading`` of sub-environment ``i``; ``placements``:
    the four ``(N,)`` arrays ``(index, shift_x, shift_y, symmetry)``, ``None`` without
    currents.
    """

    metrics: BatchMetrics
    tracks: dict[int, np.ndarray]
    placements: Placements | None


class _Rollout:
    """Bookkeeping of one batch: first-episode metrics, leg ends and tracked trajectories."""

    def __init__(self, info: Mapping[str, Any], n_legs: np.ndarray, track: Sequence[int]):
        n = len(n_legs)
        self.out = BatchMetrics.zeros(n, int(n_legs.max()))
        self.prev = np.asarray(info["waypoints_reached"]).copy()
        for i in np.flatnonzero(self.prev > 0).tolist():
            self.out.leg_end[i, : self.prev[i]] = 0.0  # targets inside the start ball: 0 time
        self.done = np.zeros(n, dtype=bool)
        self.tracks = {i: [_pose(info, i)] for i in track}
        self.step = 0

    def update(self, info: Mapping[str, Any], ended: np.ndarray, stride: int) -> None:
        out, active = self.out, ~self.done
        self.step += 1
        out.cost_time[active] -= info["reward_time"][active]
        out.cost_control[active] -= info["reward_control"][active]
        out.cost_boundary[active] -= info["reward_boundary"][active]
        reached = np.asarray(info["waypoints_reached"])
        for i in np.flatnonzero(active & (reached > self.prev)).tolist():
            out.leg_end[i, self.prev[i] : reached[i]] = info["time"][i]
        self.prev = np.where(active, reached, self.prev)
        for i, tr in self.tracks.items():
            if active[i] and (self.step % stride == 0 or ended[i]):
                tr.append(_pose(info, i))
        fin = active & ended
        if fin.any():
            out.time[fin] = info["time"][fin]
            out.reached[fin] = reached[fin]
            out.lost[fin] = info["reason"][fin] == REASON_LOST
            out.truncated[fin] = info["reason"][fin] == REASON_TIME
            self.done |= fin


def _pose(info: Mapping[str, Any], i: int) -> tuple[float, float, float]:
    return float(info["x"][i]), float(info["y"][i]), float(info["heading"][i])


#: The vector env's reset option that fixes the sub-environments' current placements.
FIXED_PLACEMENT_OPTION = "current_placements"


def run_batch(
    predictor: Predictor,
    config: AUVConfig,
    missions: Sequence[np.ndarray],
    seeds: Sequence[int],
    *,
    track: Sequence[int] = (),
    stride: int = TRAJECTORY_STRIDE,
    placements: Sequence[PlacementTuple] | None = None,
    headings: Sequence[float] | None = None,
) -> BatchRun:
    """Run one first episode per sub-environment: ``missions[i]`` with ``seeds[i]``.

    Returns a :class:`BatchRun` (a ``(metrics, tracks, placements)`` tuple): the
    per-episode :class:`BatchMetrics`, the trajectories of the sub-environments in
    ``track`` (``(T, 3)`` arrays of ``x, y, heading`` at the start, every ``stride``-th
    step and the last step) and the sub-environments' current placements. ``placements``
    (one ``(field, shift_x, shift_y, symmetry)`` per sub-environment) fixes the current
    placements through the env's ``"current_placements"`` reset option; the episodes'
    other draws (heading, noise) still follow their seeds. ``headings`` (one per
    sub-environment) fixes the start headings through the env's ``"heading"`` option (the
    heading is still drawn, so the noise stays the seed's). A predictor with ``bind`` is
    bound to the env (``predictor.bind(env)``) after the reset; a predictor with
    ``set_active`` is given the mask of the sub-environments still running their first
    episode before each ``predict``.
    """
    from auv_gym.envs.vector import AUVWaypointVectorEnv

    n = len(missions)
    if len(seeds) != n:
        raise ValueError(f"seeds must hold one seed per mission ({n}); got {len(seeds)}")
    venv = AUVWaypointVectorEnv(num_envs=n, config=config)
    obs, info = _reset(venv, seeds, missions, placements, headings)
    current = venv.current_placements
    place = None if current is None else _copy_placements(current)
    bind = getattr(predictor, "bind", None)
    if callable(bind):
        bind(venv)
    set_active = getattr(predictor, "set_active", None)
    roll = _Rollout(info, np.array([len(m) - 1 for m in missions]), track)
    while not roll.done.all():
        if callable(set_active):
            set_active(~roll.done)
        action, _ = predictor.predict(obs, deterministic=True)
        action = np.asarray(action, dtype=np.float32).reshape(n, 1)
        action[roll.done] = 0.0
        obs, _, terminated, truncated, info = venv.step(action)
        roll.update(info, terminated | truncated, stride)
    venv.close()
    tracks = {i: np.asarray(t) for i, t in roll.tracks.items()}
    return BatchRun(roll.out, tracks, place)


def _reset(
    venv: Any,
    seeds: Sequence[int],
    missions: Sequence[np.ndarray],
    placements: Sequence[PlacementTuple] | None,
    headings: Sequence[float] | None = None,
) -> tuple[np.ndarray, dict[str, Any]]:
    options: dict[str, Any] = {"missions": list(missions)}
    if headings is not None:
        options["heading"] = [float(h) for h in headings]
    if placements is not None:
        if len(placements) != len(missions):
            raise ValueError(
                f"placements must hold one placement per mission ({len(missions)}); "
                f"got {len(placements)}"
            )
        options[FIXED_PLACEMENT_OPTION] = [tuple(p) for p in placements]
    try:
        obs, info = venv.reset(seed=list(seeds), options=options)
    except ValueError as exc:
        if placements is not None and FIXED_PLACEMENT_OPTION in str(exc) and "unknown" in str(exc):
            raise ValueError(
                f"fixed current placements need the vector env's reset option "
                f"{FIXED_PLACEMENT_OPTION!r}, which this env does not accept ({exc})"
            ) from exc
        raise
    if placements is not None:
        got = venv.current_placements
        if got is None or any(placement_of(got, i) != tuple(p) for i, p in enumerate(placements)):
            raise ValueError("the env did not apply the fixed current placements")
    return obs, info


def _copy_placements(current: Sequence[np.ndarray]) -> Placements:
    a, b, c, d = (np.array(p, copy=True) for p in current)
    return a, b, c, d


def placement_of(place: Sequence[np.ndarray] | None, i: int) -> PlacementTuple | None:
    if place is None:
        return None
    return int(place[0][i]), float(place[1][i]), float(place[2][i]), int(place[3][i])
