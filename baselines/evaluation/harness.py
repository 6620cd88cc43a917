"""Rollouts of every agent on every (setting, mission) on common random numbers.

:func:`evaluate` runs each (agent, setting) as one batch of the native vector env through
:func:`auv_gym.benchmark.rollout.run_batch`, with per-episode seeds from the mission names
(:mod:`~baselines.evaluation.seeds`), and returns the :class:`Evaluation`; how the seeds,
batches and privileged agents work: docs/MODEL.md §7.6.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from auv_gym.benchmark.policies import TORCH_THREADS, check_torch_threads, limit_torch_threads
from auv_gym.benchmark.rollout import (
    BatchRun,
    placement_of,
    run_batch,
)
from auv_gym.config import AUVConfig
from auv_gym.envs.common import coerce_mission
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.validation import check_int, require_extra
from baselines.evaluation.agents import FIG6_SETTINGS, Agent, Predictor, Setting, as_agent
from baselines.evaluation.missions import mission_kind
from baselines.evaluation.records import (
    EpisodeRecord,
    Evaluation,
    PlacementTuple,
    RunKey,
    TrackKey,
    failure_cost,
)
from baselines.evaluation.seeds import episode_seeds


def episode0_placements(
    config: AUVConfig, missions: Mapping[str, np.ndarray], seed: int
) -> dict[str, PlacementTuple | None]:
    """Each mission's *fixed* current placement: the one its episode 0 draws.

    That is the placement :func:`run_batch` meets in episode 0 of the mission (seed
    ``episode_seeds(seed, name, 1)[0]``), read from one reset of the vector env; ``None``
    for every mission when ``config`` has no current.
    """
    names = list(missions)
    venv = AUVWaypointVectorEnv(num_envs=len(names), config=config)
    seeds = [episode_seeds(seed, m, 1)[0] for m in names]
    venv.reset(seed=seeds, options={"missions": [missions[m] for m in names]})
    place = venv.current_placements
    venv.close()
    return {m: placement_of(place, i) for i, m in enumerate(names)}


def _episode_records(
    agent: str,
    setting: str,
    mission: str,
    n_legs: int,
    run: BatchRun,
    rows: range,
    seeds: Sequence[int],
    failure: float,
) -> list[EpisodeRecord]:
    """The records of the batch rows ``rows`` (episodes ``0, 1, ...`` of one mission);
    ``failure``: the mission's :func:`~baselines.evaluation.records.failure_cost`."""
    out = run.metrics
    records = []
    for e, i in enumerate(rows):
        legs = np.diff(np.concatenate([[0.0], out.leg_end[i, :n_legs]]))
        ct, cc, cb = out.cost_time[i], out.cost_control[i], out.cost_boundary[i]
        p = placement_of(run.placements, i) or (None, None, None, None)
        records.append(
            EpisodeRecord(
                agent=agent, setting=setting, mission=mission, episode=e, seed=seeds[i],
                n_targets=n_legs, mission_time=float(out.time[i]), cost=float(ct + cc + cb),
                cost_time=float(ct), cost_control=float(cc), cost_boundary=float(cb),
                waypoints_reached=int(out.reached[i]),
                reached_all=bool(out.reached[i] == n_legs),
                lost=bool(out.lost[i]), truncated=bool(out.truncated[i]),
                leg_times=[float(x) for x in legs], placement_field=p[0],
                placement_shift_x=p[1], placement_shift_y=p[2], placement_symmetry=p[3],
                failure_cost=failure,
            )
        )  # fmt: skip
    return records


def _check_evaluate_args(
    agents: Mapping[str, Any],
    missions: Mapping[str, Any],
    episodes: int,
    seed: int,
    agent_missions: Mapping[str, Sequence[str]] | None,
) -> tuple[int, int, dict[str, list[str]]]:
    """Checks :func:`evaluate`'s arguments: ``(episodes, seed, agent_missions as lists)``
    (``agent_settings`` is checked the same way by :func:`_restrict`)."""
    episodes = check_int("episodes", episodes, 1, 100_000)
    seed = check_int("seed", seed, 0)
    if not agents:
        raise ValueError("agents must name at least one agent")
    if not missions:
        raise ValueError("missions must name at least one mission")
    return episodes, seed, _restrict("agent_missions", "mission", agents, agent_missions, missions)


def _restrict(
    what: str,
    kind: str,
    agents: Mapping[str, Any],
    chosen_by: Mapping[str, Sequence[str]] | None,
    names: Sequence[str] | Mapping[str, Any],
) -> dict[str, list[str]]:
    """``chosen_by`` checked (agents known, each a non-empty list of known ``names``), as
    lists in the order of ``names``."""
    out: dict[str, list[str]] = {}
    allowed = list(names)
    for name, chosen in (chosen_by or {}).items():
        if name not in agents:
            raise ValueError(f"{what}: {name!r} is not an agent; agents: {list(agents)}")
        if isinstance(chosen, str) or not chosen:
            raise ValueError(f"{what}[{name!r}] must be a non-empty list of {kind} names")
        unknown = [m for m in chosen if m not in allowed]
        if unknown:
            raise ValueError(f"{what}[{name!r}]: unknown {kind}s {unknown}; {kind}s: {allowed}")
        out[name] = [m for m in allowed if m in set(chosen)]
    return out


class _Batch(NamedTuple):
    """One (agent, setting) batch: its missions, and per row the mission, seed, placement."""

    names: list[str]
    missions: list[np.ndarray]
    seeds: list[int]
    placements: list[PlacementTuple] | None


def _batch(
    ev: Evaluation, names: Sequence[str], fixed: Mapping[str, PlacementTuple | None] | None
) -> _Batch:
    e = ev.n_episodes
    missions = [ev.missions[m] for m in names for _ in range(e)]
    seeds = [s for m in names for s in episode_seeds(ev.seed, m, e)]
    place: list[PlacementTuple] | None = None
    if fixed is not None:
        found = [p for m in names if (p := fixed[m]) is not None]
        if len(found) == len(names):  # a setting with currents
            place = [p for p in found for _ in range(e)]
    return _Batch(list(names), missions, seeds, place)


#: Counters a predictor may expose; their increase over a job goes to ``ev.diagnostics``.
DIAGNOSTIC_COUNTERS = ("fallback_steps", "steps")


def _run_job(
    ev: Evaluation, agent: Agent, setting: Setting, fixed: Any, threads: int | None
) -> None:
    """Run ``agent`` in ``setting`` on its missions (torch on ``threads``, once the agent is
    built: it may import torch) and add the results to ``ev``."""
    cfg = agent.env_config(setting.config(ev.base_config))
    batch = _batch(ev, ev.missions_of(agent.name), fixed)
    first = [j * ev.n_episodes for j in range(len(batch.names))]
    t0 = time.perf_counter()
    predictor = agent.build(cfg)
    before = {k: int(getattr(predictor, k, 0)) for k in DIAGNOSTIC_COUNTERS}
    with limit_torch_threads(threads):
        run = run_batch(predictor, cfg, batch.missions, batch.seeds, track=first,
                        placements=batch.placements)  # fmt: skip
    key = RunKey(agent.name, setting.name)
    ev.wall_time[key] = time.perf_counter() - t0
    if any(hasattr(predictor, k) for k in DIAGNOSTIC_COUNTERS):
        ev.diagnostics[key] = {
            k: int(getattr(predictor, k, 0)) - before[k] for k in DIAGNOSTIC_COUNTERS
        }
    for j, mname in enumerate(batch.names):
        i0 = first[j]
        ev.trajectories[TrackKey(agent.name, setting.name, mname)] = run.tracks[i0]
        ev.placements[(setting.name, mname)] = placement_of(run.placements, i0)
        rows = range(i0, i0 + ev.n_episodes)
        n_legs = len(ev.missions[mname]) - 1
        failure = failure_cost(cfg, n_legs + 1)
        ev.episodes += _episode_records(
            agent.name, setting.name, mname, n_legs, run, rows, batch.seeds, failure
        )


def evaluate(
    agents: Mapping[str, Agent | Predictor],
    missions: Mapping[str, Any],
    settings: Sequence[Setting] = FIG6_SETTINGS,
    episodes: int = 16,
    seed: int = 0,
    *,
    base_config: AUVConfig | None = None,
    progress: bool = True,
    fixed_current: bool = False,
    agent_missions: Mapping[str, Sequence[str]] | None = None,
    agent_settings: Mapping[str, Sequence[str]] | None = None,
    torch_threads: int | None = TORCH_THREADS,
) -> Evaluation:
    """Every agent on every (setting, mission), ``episodes`` episodes each, same seeds.

    ``agents`` maps names to :class:`Agent` (built per setting) or to plain predictors
    (``obs_mode`` inferred). ``missions`` maps names to ``(n, 2)`` waypoints,
    :class:`auv_gym.planning.Mission` or :class:`~baselines.evaluation.missions.MissionSource`
    (which carries the mission's kind). ``base_config`` (default :class:`AUVConfig`) is
    overridden by each setting; its ``dt`` is the control step every agent acts at.

    ``fixed_current``: in settings with currents, every episode of a mission meets the
    same current placement, the one its episode 0 draws (:func:`episode0_placements`), so
    a privileged agent's solves are per (mission, leg); headings and noise still vary per
    episode (common random numbers). ``agent_missions`` restricts an agent to some of the
    missions (e.g. an expensive oracle to a subset); the others run every mission.
    ``agent_settings`` likewise restricts an agent to some settings (by name).

    ``torch_threads``: torch's thread count while the agents run, restored afterwards
    (default 1, as :func:`auv_gym.benchmark.evaluate`: an SB3 MLP is fastest on one, and
    far faster on a loaded machine); ``None`` leaves torch's setting.
    """
    episodes, seed, chosen = _check_evaluate_args(agents, missions, episodes, seed, agent_missions)
    threads = check_torch_threads(torch_threads)
    in_settings = _restrict("agent_settings", "setting", agents, agent_settings,
                            [s.name for s in settings])  # fmt: skip
    base = base_config or AUVConfig()
    resolved = {name: as_agent(name, a) for name, a in agents.items()}
    ev = Evaluation(
        episodes=[], agents=list(resolved), settings=list(settings),
        missions={name: coerce_mission(m, base) for name, m in missions.items()},
        n_episodes=episodes, seed=seed, base_config=base, trajectories={}, placements={},
        wall_time={}, mission_kinds={name: mission_kind(m) for name, m in missions.items()},
        fixed_current=fixed_current, agent_missions=chosen, agent_settings=in_settings,
    )  # fmt: skip
    jobs = [(a, s) for s in settings for a in resolved.values() if ev.runs(a.name, s.name)]
    bar = _progress_bar(len(jobs)) if progress else None
    fixed: dict[str, Any] = {}
    for agent, setting in jobs:
        if bar is not None:
            bar.set_postfix_str(f"{agent.name} / {setting.name}")
        if fixed_current and setting.name not in fixed:
            fixed[setting.name] = episode0_placements(setting.config(base), ev.missions, seed)
        _run_job(ev, agent, setting, fixed.get(setting.name), threads)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return ev


def _progress_bar(total: int) -> Any:
    tqdm = require_extra("tqdm.auto", "learn", "the evaluation progress bar").tqdm
    return tqdm(total=total, desc="evaluate", unit="run")
