"""Benchmark agents on the same missions, current fields and noise (common random numbers).

:func:`evaluate` runs every agent on every (setting, mission) with the same per-episode
seeds. Each episode seed fixes, through the environment's fixed draw order (see
``AUVWaypoint-v0``'s docstring), the start heading, the current placement (field, shift,
symmetry) and the whole noise sequence -- noise drawn at step ``k`` never depends on the
actions taken -- so two agents see the same current field and the same Wiener increments,
and their per-episode costs can be compared pairwise. The seed of episode ``e`` of the
mission named ``m`` is ``SeedSequence([seed, crc32(m)]).generate_state(episodes)[e]``: it
does not depend on the agent, the setting (so settings, too, share noise draws, scaled by
their ``sigma``) or the other missions evaluated with it (so two reports with different
mission sets are comparable episode by episode on the missions they share).

All episodes of one (agent, setting) -- every mission times every episode -- run as one
batch of the native vector environment (:class:`auv_gym.envs.vector.AUVWaypointVectorEnv`,
one sub-environment per episode, missions given per sub-environment). A sub-environment is
counted up to the end of its *first* episode only; its NEXT_STEP autoreset afterwards is
ignored (its actions are 0 and its rewards are not added).

Per-episode metrics (:class:`EpisodeRecord`): mission time, cost = -return = the paper's
eq. 9 summed over the legs (``cost_time`` + ``cost_control``) plus ``cost_boundary``
(eq. 23's penalty when lost), waypoints reached, lost, truncated, and the time of each
leg. Aggregates (:func:`summarize`): means with 95 % confidence intervals (Student t per
mission; over missions the stratified mean of the per-mission means, each mission a
stratum with its own variance, Student t with Welch-Satterthwaite degrees of freedom),
success / lost / truncated rates with Wilson intervals, and the paired difference agent -
reference (default ``"HJB"``) per episode with its interval, also relative to the
reference's mean. The paired difference over several missions also gets an interval
*across missions* (Student t over the per-mission mean differences, ``M - 1`` degrees of
freedom): the stratified interval answers "on these missions", the across-missions one
"on missions like these", treating the missions as a sample too.

:func:`write_report` writes ``table.md`` (also printed), ``episodes.csv``,
``summary.json``, ``fig6_<mission>.png`` (the paper's Fig. 6: every agent's trajectory on
the mission in each setting, currents as a quiver, targets as dashed circles) and
``costs.png`` (distributions of mission costs per agent and setting, and of the paired
differences), all written atomically.
"""

from __future__ import annotations

import csv
import io
import math
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0)
from auv_gym.config import AUVConfig, _check_int
from auv_gym.envs.common import coerce_mission
from auv_gym.io import write_atomic, write_json_atomic, write_text_atomic

#: Two-sided confidence level of every interval.
CONFIDENCE = 0.95
#: Name of the agent the paired differences are taken against by default.
REFERENCE_AGENT = "HJB"
#: Trajectories kept for the figures: every ``TRAJECTORY_STRIDE``-th step of episode 0.
TRAJECTORY_STRIDE = 10
#: Where the shipped SA-planned missions live (``*.json``, :class:`auv_gym.planning.Mission`).
MISSIONS_DIR = Path(__file__).with_name("missions")
#: The file beside the missions that records how they were made (not a mission).
MANIFEST = "manifest.json"


class Predictor(Protocol):
    """SB3's ``predict`` protocol (``stable_baselines3.PPO`` and ``HJBAgent`` both have it)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]: ...


@dataclass(frozen=True)
class Setting:
    """An evaluation condition: AUVConfig overrides applied to the base config.

    An agent built per setting (the HJB agent) is solved for the setting's own physics, so
    in Fig. 6c (``sigma`` = 0.25) the HJB feedback is the one computed for ``sigma`` = 0.25.
    """

    name: str
    label: str
    overrides: dict[str, Any] = field(default_factory=dict)

    def config(self, base: AUVConfig) -> AUVConfig:
        return base.replace(**self.overrides)


#: The paper's three Fig. 6 cases. (c) keeps the GP currents of (b) ("a more variable
#: ocean current (sigma = 0.25)", Results) with the HJB control computed for sigma = 0.25.
FIG6_SETTINGS: tuple[Setting, ...] = (
    Setting("a_no_current", "(a) no currents, σ = 0.05", {"current_model": "none", "sigma": 0.05}),
    Setting(
        "b_gp_current", "(b) GP currents, σ = 0.05", {"current_model": "gradient", "sigma": 0.05}
    ),
    Setting(
        "c_gp_sigma025", "(c) GP currents, σ = 0.25", {"current_model": "gradient", "sigma": 0.25}
    ),
)


@dataclass(frozen=True)
class Agent:
    """A named agent: ``build(config)`` returns its predictor for one setting's config.

    ``obs_mode`` is the observation the predictor acts on (``"paper"`` or ``"extended"``);
    the environment is made with it.
    """

    name: str
    obs_mode: str
    build: Callable[[AUVConfig], Predictor]
    description: str = ""

    @classmethod
    def fixed(cls, name: str, predictor: Any, obs_mode: str | None = None) -> Agent:
        """The same predictor in every setting; ``obs_mode`` from its observation space."""
        if obs_mode is None:
            space = getattr(predictor, "observation_space", None)
            dim = None if space is None else int(np.prod(space.shape))
            obs_mode = {2: "paper", 11: "extended"}.get(dim or 0, "")
            if not obs_mode:
                raise ValueError(
                    f"obs_mode of agent {name!r} must be given (cannot infer it from {space})"
                )
        return cls(name, obs_mode, lambda _cfg: predictor)

    @classmethod
    def hjb(cls, name: str = REFERENCE_AGENT, **grid: Any) -> Agent:
        """The HJB feedback, solved (or loaded from the cache) for each setting's physics."""

        def build(cfg: AUVConfig) -> Predictor:
            from auv_gym.hjb import HJBConfig
            from baselines.hjb_agent import HJBAgent

            agent: Predictor = HJBAgent.from_config(HJBConfig.from_env_config(cfg, **grid))
            return agent

        return cls(name, "paper", build, "HJB feedback u(r, phi) solved for the setting's sigma")

    @classmethod
    def ppo(cls, name: str, path: str | Path) -> Agent:
        """A saved SB3 PPO model (``PPO.load`` alone; it acts on raw observations)."""
        from stable_baselines3 import PPO

        model = PPO.load(str(path), device="cpu")
        agent = cls.fixed(name, model)
        return cls(agent.name, agent.obs_mode, agent.build, f"PPO {Path(path).name}")


@dataclass
class EpisodeRecord:
    """One episode's metrics (a CSV row)."""

    agent: str
    setting: str
    mission: str
    episode: int
    seed: int
    n_targets: int
    mission_time: float
    cost: float
    cost_time: float
    cost_control: float
    cost_boundary: float
    waypoints_reached: int
    reached_all: bool
    lost: bool
    truncated: bool
    leg_times: list[float]


@dataclass
class Evaluation:
    """What :func:`evaluate` measured (``trajectories`` are episode 0's, for figures)."""

    episodes: list[EpisodeRecord]
    agents: list[str]
    settings: list[Setting]
    missions: dict[str, np.ndarray]
    n_episodes: int
    seed: int
    base_config: AUVConfig
    trajectories: dict[tuple[str, str, str], np.ndarray]
    placements: dict[tuple[str, str], tuple[int, float, float, int] | None]
    wall_time: dict[str, float]


def mission_key(mission: str) -> int:
    """A stable 32-bit key of a mission's name: ``zlib.crc32(name.encode("utf-8"))``."""
    return zlib.crc32(mission.encode("utf-8"))


def episode_seeds(seed: int, mission: str, episodes: int) -> list[int]:
    """Per-episode seeds of the mission named ``mission``.

    ``SeedSequence([seed, crc32(mission)]).generate_state(episodes, uint32)``: independent of
    the agent, the setting and the mission's position among the missions evaluated.
    """
    if not isinstance(mission, str):
        raise ValueError(f"mission must be a mission name (str); got {mission!r}")
    state = np.random.SeedSequence([seed, mission_key(mission)]).generate_state(episodes, np.uint32)
    return [int(s) for s in state]


def _as_agent(name: str, agent: Any) -> Agent:
    return agent if isinstance(agent, Agent) else Agent.fixed(name, agent)


def run_batch(
    predictor: Predictor,
    config: AUVConfig,
    missions: Sequence[np.ndarray],
    seeds: Sequence[int],
    *,
    track: Sequence[int] = (),
    stride: int = TRAJECTORY_STRIDE,
) -> tuple[dict[str, np.ndarray], dict[int, np.ndarray], Any]:
    """Run one first episode per sub-environment: ``missions[i]`` with ``seeds[i]``.

    Returns per-episode arrays (``time``, ``cost_time``, ``cost_control``,
    ``cost_boundary``, ``reached``, ``lost``, ``truncated``, ``leg_end``: the time each leg
    was completed, 0 for targets already reached at reset, NaN if not reached), the trajectories of the sub-environments in ``track``
    (``(T, 3)`` arrays of ``x, y, heading`` at the start, every ``stride``-th step and the
    last step) and the sub-environments' current placements (``None`` without currents).
    """
    from auv_gym.envs.vector import AUVWaypointVectorEnv

    n = len(missions)
    if len(seeds) != n:
        raise ValueError(f"seeds must hold one seed per mission ({n}); got {len(seeds)}")
    venv = AUVWaypointVectorEnv(num_envs=n, config=config)
    obs, info = venv.reset(seed=list(seeds), options={"missions": list(missions)})
    current = venv.current_placements
    placements = None if current is None else tuple(np.array(p, copy=True) for p in current)
    n_legs = np.array([len(m) - 1 for m in missions])
    leg_end = np.full((n, int(n_legs.max())), np.nan)
    out: dict[str, np.ndarray] = {
        "time": np.zeros(n),
        "cost_time": np.zeros(n),
        "cost_control": np.zeros(n),
        "cost_boundary": np.zeros(n),
        "reached": np.zeros(n, dtype=np.int64),
        "lost": np.zeros(n, dtype=bool),
        "truncated": np.zeros(n, dtype=bool),
    }
    prev = np.asarray(info["waypoints_reached"]).copy()
    for i in np.flatnonzero(prev > 0).tolist():
        leg_end[i, : prev[i]] = 0.0  # targets already inside the start ball: legs of 0 time
    done = np.zeros(n, dtype=bool)
    tracks: dict[int, list[tuple[float, float, float]]] = {
        i: [(float(info["x"][i]), float(info["y"][i]), float(info["heading"][i]))] for i in track
    }
    step = 0
    while not done.all():
        action, _ = predictor.predict(obs, deterministic=True)
        action = np.asarray(action, dtype=np.float32).reshape(n, 1)
        action[done] = 0.0
        obs, _, terminated, truncated, info = venv.step(action)
        step += 1
        active = ~done
        out["cost_time"][active] -= info["reward_time"][active]
        out["cost_control"][active] -= info["reward_control"][active]
        out["cost_boundary"][active] -= info["reward_boundary"][active]
        reached = np.asarray(info["waypoints_reached"])
        for i in np.flatnonzero(active & (reached > prev)).tolist():
            leg_end[i, prev[i] : reached[i]] = info["time"][i]
        prev = np.where(active, reached, prev)
        for i in tracks:
            if active[i] and (step % stride == 0 or terminated[i] or truncated[i]):
                tracks[i].append(
                    (float(info["x"][i]), float(info["y"][i]), float(info["heading"][i]))
                )
        fin = active & (terminated | truncated)
        if fin.any():
            out["time"][fin] = info["time"][fin]
            out["reached"][fin] = reached[fin]
            reason = info["reason"]
            out["lost"][fin] = reason[fin] == "lost"
            out["truncated"][fin] = reason[fin] == "time_limit"
            done |= fin
    venv.close()
    out["leg_end"] = leg_end
    return out, {i: np.asarray(t) for i, t in tracks.items()}, placements


def evaluate(
    agents: Mapping[str, Agent | Predictor],
    missions: Mapping[str, Any],
    settings: Sequence[Setting] = FIG6_SETTINGS,
    episodes: int = 16,
    seed: int = 0,
    *,
    base_config: AUVConfig | None = None,
    progress: bool = True,
) -> Evaluation:
    """Every agent on every (setting, mission), ``episodes`` episodes each, same seeds.

    ``agents`` maps names to :class:`Agent` (built per setting) or to plain predictors
    (``obs_mode`` inferred). ``missions`` maps names to ``(n, 2)`` waypoints or
    :class:`auv_gym.planning.Mission`. ``base_config`` (default :class:`AUVConfig`) is
    overridden by each setting; its ``dt`` is the control step every agent acts at.
    """
    _check_int("episodes", episodes, 1, 100_000)
    _check_int("seed", seed, 0)
    if not agents:
        raise ValueError("agents must name at least one agent")
    if not missions:
        raise ValueError("missions must name at least one mission")
    base = base_config or AUVConfig()
    resolved = {name: _as_agent(name, a) for name, a in agents.items()}
    wps = {name: coerce_mission(m, base) for name, m in missions.items()}
    names = list(wps)
    batch_missions = [wps[m] for m in names for _ in range(episodes)]
    batch_seeds = [s for name in names for s in episode_seeds(seed, name, episodes)]
    first = [j * episodes for j in range(len(names))]
    records: list[EpisodeRecord] = []
    trajectories: dict[tuple[str, str, str], np.ndarray] = {}
    placements: dict[tuple[str, str], tuple[int, float, float, int] | None] = {}
    wall: dict[str, float] = {}
    jobs = [(a, s) for s in settings for a in resolved.values()]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(jobs), desc="evaluate", unit="run")
    for agent, setting in jobs:
        cfg = setting.config(base).replace(obs_mode=agent.obs_mode)
        if bar is not None:
            bar.set_postfix_str(f"{agent.name} / {setting.name}")
        t0 = time.perf_counter()
        predictor = agent.build(cfg)
        out, tracks, place = run_batch(predictor, cfg, batch_missions, batch_seeds, track=first)
        wall[f"{agent.name}/{setting.name}"] = time.perf_counter() - t0
        for j, mname in enumerate(names):
            trajectories[(agent.name, setting.name, mname)] = tracks[first[j]]
            i0 = first[j]
            placements[(setting.name, mname)] = (
                None if place is None else tuple(p[i0].item() for p in place)
            )
            n_legs = len(wps[mname]) - 1
            for e in range(episodes):
                i = i0 + e
                ends = out["leg_end"][i, :n_legs]
                legs = np.diff(np.concatenate([[0.0], ends]))
                ct, cc, cb = out["cost_time"][i], out["cost_control"][i], out["cost_boundary"][i]
                records.append(
                    EpisodeRecord(
                        agent=agent.name, setting=setting.name, mission=mname, episode=e,
                        seed=batch_seeds[i], n_targets=n_legs,
                        mission_time=float(out["time"][i]), cost=float(ct + cc + cb),
                        cost_time=float(ct), cost_control=float(cc), cost_boundary=float(cb),
                        waypoints_reached=int(out["reached"][i]),
                        reached_all=bool(out["reached"][i] == n_legs),
                        lost=bool(out["lost"][i]), truncated=bool(out["truncated"][i]),
                        leg_times=[float(x) for x in legs],
                    )
                )  # fmt: skip
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return Evaluation(
        episodes=records,
        agents=list(resolved),
        settings=list(settings),
        missions=wps,
        n_episodes=episodes,
        seed=seed,
        base_config=base,
        trajectories=trajectories,
        placements=placements,
        wall_time=wall,
    )


# ---------------------------------------------------------------------------- statistics
def mean_ci(x: Sequence[float] | np.ndarray, confidence: float = CONFIDENCE) -> dict[str, float]:
    """Mean with a Student-t interval: ``mean +- t_{(1+c)/2, n-1} s / sqrt(n)``.

    ``n = 1`` gives an infinite half-width (no spread to estimate); ``n = 0`` NaN.
    """
    from scipy import stats

    a = np.asarray(x, dtype=np.float64)
    n = a.size
    if n == 0:
        return {"mean": math.nan, "ci_low": math.nan, "ci_high": math.nan, "half_width": math.nan,
                "std": math.nan, "n": 0}  # fmt: skip
    mean = float(a.mean())
    if n == 1:
        half, std = math.inf, math.nan
    else:
        std = float(a.std(ddof=1))
        half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * std / math.sqrt(n))
    return {"mean": mean, "ci_low": mean - half, "ci_high": mean + half, "half_width": half,
            "std": std, "n": int(n)}  # fmt: skip


def stratified_mean_ci(
    groups: Sequence[Sequence[float] | np.ndarray], confidence: float = CONFIDENCE
) -> dict[str, float]:
    """Mean over strata of the stratum means, ``(1/M) sum_m mean_m``, with a Student-t interval.

    ``se^2 = (1/M^2) sum_m v_m`` with ``v_m = s_m^2 / n_m``: missions are fixed strata (not
    a random sample of missions), episodes within a mission are i.i.d. The half-width is
    ``t_{(1+c)/2, df} se`` with the Welch-Satterthwaite degrees of freedom
    ``df = (sum_m v_m)^2 / sum_m (v_m^2 / (n_m - 1))`` (Satterthwaite 1946; Welch 1947):
    with few episodes per mission the normal ``z`` would undercover (about 81 % instead of
    95 % at ``n_m = 2``). With one stratum this is :func:`mean_ci`. All strata with zero
    variance give a zero half-width; a stratum with one episode an infinite one.
    """
    from scipy import stats

    arrs = [np.asarray(g, dtype=np.float64) for g in groups if len(g)]
    if len(arrs) == 1:
        return mean_ci(arrs[0], confidence)
    if not arrs:
        return mean_ci([], confidence)
    m = len(arrs)
    mean = float(np.mean([a.mean() for a in arrs]))
    if any(a.size < 2 for a in arrs):
        half = math.inf
    else:
        v = np.array([a.var(ddof=1) / a.size for a in arrs])
        dof = np.array([a.size - 1 for a in arrs], dtype=np.float64)
        total = float(v.sum())
        if total == 0.0:
            half = 0.0
        else:
            df = total**2 / float(np.sum(v**2 / dof))
            half = float(stats.t.ppf(0.5 + confidence / 2, df) * math.sqrt(total) / m)
    n = int(sum(a.size for a in arrs))
    return {"mean": mean, "ci_low": mean - half, "ci_high": mean + half, "half_width": half,
            "std": float(np.concatenate(arrs).std(ddof=1)) if n > 1 else math.nan, "n": n}  # fmt: skip


def wilson_ci(k: int, n: int, confidence: float = CONFIDENCE) -> dict[str, float]:
    """Proportion ``k/n`` with the Wilson score interval."""
    from scipy import stats

    if n == 0:
        return {"rate": math.nan, "ci_low": math.nan, "ci_high": math.nan, "k": 0, "n": 0}
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return {"rate": p, "ci_low": max(0.0, centre - half), "ci_high": min(1.0, centre + half),
            "k": int(k), "n": int(n)}  # fmt: skip


_MEAN_METRICS = ("cost", "mission_time", "cost_time", "cost_control", "cost_boundary",
                 "waypoints_reached")  # fmt: skip
_RATE_METRICS = ("reached_all", "lost", "truncated")


def _group_stats(recs: Sequence[EpisodeRecord], missions: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {"n": len(recs)}
    for key in _MEAN_METRICS:
        strata = [[getattr(r, key) for r in recs if r.mission == m] for m in missions]
        out[key] = stratified_mean_ci(strata)
    for key in _RATE_METRICS:
        out[key] = wilson_ci(sum(bool(getattr(r, key)) for r in recs), len(recs))
    return out


def mission_groups(names: Sequence[str]) -> dict[str, list[str]]:
    """Missions grouped by kind from their names: ``sa_*`` (SA-planned, as shipped by
    ``auv-gym plan``) and ``random_*`` (:func:`random_missions`); empty groups and a group
    holding every mission are left out."""
    out = {
        "SA-planned": [m for m in names if m.startswith("sa_")],
        "random": [m for m in names if m.startswith("random_")],
    }
    return {k: v for k, v in out.items() if v and len(v) < len(names)}


def summarize(ev: Evaluation, reference: str = REFERENCE_AGENT) -> dict[str, Any]:
    """Aggregates per (agent, setting) over all missions (scope ``"all"``), over each group
    of :func:`mission_groups` (scope ``"group:<name>"``) and per mission, and the paired
    differences ``agent - reference`` of the per-episode cost (and time) for each."""
    missions = list(ev.missions)
    kinds = mission_groups(missions)
    scopes: dict[str, list[str]] = {"all": missions}
    scopes.update({f"group:{k}": v for k, v in kinds.items()})
    scopes.update({m: [m] for m in missions})
    groups: list[dict[str, Any]] = []
    paired: list[dict[str, Any]] = []
    index = {(r.agent, r.setting, r.mission, r.episode): r for r in ev.episodes}
    for s in ev.settings:
        for a in ev.agents:
            for scope, ms in scopes.items():
                recs = [r for r in ev.episodes if r.agent == a and r.setting == s.name
                        and r.mission in ms]  # fmt: skip
                groups.append({"agent": a, "setting": s.name, "mission": scope,
                               **_group_stats(recs, ms)})  # fmt: skip
                if reference in ev.agents and a != reference:
                    paired.append(
                        {"agent": a, "reference": reference, "setting": s.name, "mission": scope,
                         **_paired_stats(index, a, reference, s.name, ms, ev.n_episodes)}
                    )  # fmt: skip
    return {
        "confidence": CONFIDENCE,
        "reference": reference if reference in ev.agents else None,
        "episodes_per_mission": ev.n_episodes,
        "seed": ev.seed,
        "agents": ev.agents,
        "settings": [asdict(s) for s in ev.settings],
        "missions": {k: v.tolist() for k, v in ev.missions.items()},
        "mission_groups": kinds,
        "base_config": asdict(ev.base_config),
        "groups": groups,
        "paired": paired,
        "wall_time_s": {k: round(v, 3) for k, v in ev.wall_time.items()},
    }


def _paired_stats(
    index: Mapping[tuple[str, str, str, int], EpisodeRecord],
    agent: str,
    reference: str,
    setting: str,
    missions: Sequence[str],
    episodes: int,
) -> dict[str, Any]:
    """Paired differences ``agent - reference`` per episode of ``cost`` and ``mission_time``.

    ``<key>``: the stratified mean over ``missions`` of the per-mission mean differences
    with its Welch-Satterthwaite t interval (:func:`stratified_mean_ci`; "on these
    missions"). ``<key>_across_missions`` (only with two or more missions): the same mean
    with the Student t interval over the ``M`` per-mission mean differences, ``M - 1``
    degrees of freedom (:func:`mean_ci`; "on missions like these", the missions a sample).
    Both also relative to the reference's (stratified) mean.
    """
    out: dict[str, Any] = {}
    for key in ("cost", "mission_time"):
        diffs, refs = [], []
        for m in missions:
            d = [getattr(index[(agent, setting, m, e)], key)
                 - getattr(index[(reference, setting, m, e)], key) for e in range(episodes)]  # fmt: skip
            diffs.append(d)
            refs.append([getattr(index[(reference, setting, m, e)], key) for e in range(episodes)])
        ref_mean = stratified_mean_ci(refs)["mean"]
        stat = _relative(stratified_mean_ci(diffs), ref_mean)
        out[key] = stat
        if len(missions) > 1:
            between = mean_ci([float(np.mean(d)) for d in diffs])
            out[f"{key}_across_missions"] = _relative(between, ref_mean)
    return out


def _relative(stat: dict[str, Any], ref_mean: float) -> dict[str, Any]:
    """``stat`` with its mean and interval ends also relative to the reference's mean."""
    stat["relative"] = stat["mean"] / ref_mean if ref_mean else math.nan
    stat["relative_ci_low"] = stat["ci_low"] / ref_mean if ref_mean else math.nan
    stat["relative_ci_high"] = stat["ci_high"] / ref_mean if ref_mean else math.nan
    return stat


# ------------------------------------------------------------------------------- reports
def _fmt_ci(stat: Mapping[str, float], digits: int = 2) -> str:
    m, h = stat["mean"], stat["half_width"]
    if not math.isfinite(m):
        return "n/a"
    return f"{m:.{digits}f} ± {h:.{digits}f}" if math.isfinite(h) else f"{m:.{digits}f}"


def _fmt_rate(stat: Mapping[str, float]) -> str:
    return f"{100 * stat['rate']:.1f} %" if math.isfinite(stat["rate"]) else "n/a"


def markdown_table(summary: Mapping[str, Any], per_mission: bool = True) -> str:
    """The report's Markdown: a table over all missions, one per mission group, and (with
    ``per_mission``) one per mission."""
    labels = {s["name"]: s["label"] for s in summary["settings"]}
    ref = summary["reference"]
    conf = int(round(100 * summary["confidence"]))
    paired = {(p["agent"], p["setting"], p["mission"]): p for p in summary["paired"]}
    head = (f"| setting | agent | cost ({conf} % CI) | mission time | targets reached | "
            f"all reached | lost | truncated | cost − {ref} ({conf} % CI) | relative | "
            f"cost − {ref} across missions ({conf} % CI) |")  # fmt: skip
    rule = "|" + "---|" * 11
    lines = [
        f"Mission cost = −return = eq. 9 summed over legs + boundary penalty; "
        f"{summary['episodes_per_mission']} episodes per mission, common random numbers "
        f"(seed {summary['seed']}). Intervals: Student t per mission; over missions the "
        f"stratified mean of mission means (Welch–Satterthwaite t, the missions fixed); "
        f"'across missions': Student t over the per-mission mean differences (M − 1 "
        f"degrees of freedom, the missions a sample).",
        "",
    ]
    kinds = summary.get("mission_groups", {})
    scopes = ["all", *(f"group:{k}" for k in kinds)]
    scopes += list(summary["missions"]) if per_mission else []
    for scope in scopes:
        if scope == "all":
            title = f"All missions ({len(summary['missions'])})"
        elif scope.startswith("group:"):
            names = kinds[scope.removeprefix("group:")]
            title = f"{scope.removeprefix('group:')} missions ({len(names)})"
        else:
            title = f"Mission `{scope}`"
        lines += [f"### {title}", "", head, rule]
        for g in summary["groups"]:
            if g["mission"] != scope:
                continue
            p = paired.get((g["agent"], g["setting"], scope))
            diff = rel = across = "—"
            if p is not None:
                diff = _fmt_ci(p["cost"])
                rel = f"{100 * p['cost']['relative']:+.1f} %"
                if "cost_across_missions" in p:
                    across = _fmt_ci(p["cost_across_missions"])
            lines.append(
                f"| {labels.get(g['setting'], g['setting'])} | {g['agent']} | {_fmt_ci(g['cost'])} "
                f"| {_fmt_ci(g['mission_time'])} | {_fmt_ci(g['waypoints_reached'], 2)} "
                f"| {_fmt_rate(g['reached_all'])} | {_fmt_rate(g['lost'])} "
                f"| {_fmt_rate(g['truncated'])} | {diff} | {rel} | {across} |"
            )
        lines.append("")
    return "\n".join(lines)


def episodes_csv(ev: Evaluation) -> str:
    """All episodes, one row each; ``leg_time_<k>`` columns (blank where not reached)."""
    max_legs = max((len(r.leg_times) for r in ev.episodes), default=0)
    cols = [f.name for f in EpisodeRecord.__dataclass_fields__.values() if f.name != "leg_times"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols + [f"leg_time_{k + 1}" for k in range(max_legs)])
    for r in ev.episodes:
        row = [getattr(r, c) for c in cols]
        row = [repr(v) if isinstance(v, float) else v for v in row]
        legs = [repr(t) if math.isfinite(t) else "" for t in r.leg_times]
        w.writerow(row + legs + [""] * (max_legs - len(legs)))
    return buf.getvalue()


def _save_figure(fig: Any, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    write_atomic(path, lambda fh: fh.write(buf.getvalue()))


def fig6(ev: Evaluation, mission: str, path: Path, background: Any = None) -> None:
    """Fig. 6 for one mission: a panel per setting with every agent's episode-0 trajectory,
    the episode's current field (quiver) and the targets (dashed circles of radius delta).

    ``background`` (an :class:`auv_gym.fields.UncertaintyField`) adds ``R`` as contours.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from auv_gym.currents import CurrentBank
    from auv_gym.envs.rendering import draw_mission

    n = len(ev.settings)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.4), squeeze=False)
    wp = ev.missions[mission]
    for ax, s in zip(axes[0], ev.settings, strict=True):
        cfg = s.config(ev.base_config)
        place = ev.placements.get((s.name, mission))
        bank = CurrentBank.from_config(cfg) if place is not None else None
        trajs = {a: ev.trajectories[(a, s.name, mission)][:, :2] for a in ev.agents
                 if (a, s.name, mission) in ev.trajectories}  # fmt: skip
        if background is not None:
            pts = np.concatenate([wp, *trajs.values()])
            lo, hi = pts.min(axis=0) - 0.4, pts.max(axis=0) + 0.4
            ii = (background.lon >= lo[0]) & (background.lon <= hi[0])
            jj = (background.lat >= lo[1]) & (background.lat <= hi[1])
            if ii.sum() > 1 and jj.sum() > 1:
                ax.contour(background.lon[ii], background.lat[jj],
                           background.values[np.ix_(jj, ii)], levels=8, linewidths=0.6,
                           cmap="viridis", zorder=0)  # fmt: skip
        draw_mission(ax, wp, cfg.delta, bank=bank, placement=place, trajectories=trajs)
        ax.set_title(s.label)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"Mission {mission}: trajectories of episode 0 (same noise for every agent)")
    _save_figure(fig, path)
    plt.close(fig)


def cost_figure(ev: Evaluation, path: Path, reference: str = REFERENCE_AGENT) -> None:
    """Distributions of mission cost per agent (a panel per setting, all missions), and of
    the paired differences agent - reference."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    n = len(ev.settings)
    has_ref = reference in ev.agents and len(ev.agents) > 1
    rows = 2 if has_ref else 1
    fig, axes = plt.subplots(rows, n, figsize=(4.6 * n, 3.8 * rows), squeeze=False)
    rng = np.random.default_rng(0)  # jitter of the dots only
    index = {(r.agent, r.setting, r.mission, r.episode): r.cost for r in ev.episodes}
    for k, s in enumerate(ev.settings):
        ax = axes[0][k]
        data = [[r.cost for r in ev.episodes if r.agent == a and r.setting == s.name]
                for a in ev.agents]  # fmt: skip
        ax.boxplot(data, showfliers=False)
        ax.set_xticks(range(1, len(ev.agents) + 1), ev.agents)
        for j, d in enumerate(data):
            ax.plot(1 + j + rng.uniform(-0.15, 0.15, len(d)), d, ".", ms=3, alpha=0.5)
        ax.set_title(s.label)
        ax.set_ylabel("mission cost")
        if has_ref:
            ax2 = axes[1][k]
            keys = [(m, e) for m in ev.missions for e in range(ev.n_episodes)]
            for a in ev.agents:
                if a == reference:
                    continue
                d = [index[(a, s.name, m, e)] - index[(reference, s.name, m, e)] for m, e in keys]
                ax2.hist(d, bins=30, alpha=0.5, label=a)
            ax2.axvline(0.0, color="k", lw=0.8)
            ax2.set_xlabel(f"cost − {reference} (paired, per episode)")
            ax2.legend(fontsize=8)
    fig.tight_layout()
    _save_figure(fig, path)
    plt.close(fig)


def write_report(
    ev: Evaluation,
    out_dir: str | Path,
    *,
    reference: str = REFERENCE_AGENT,
    figures: bool = True,
    background: Any = None,
    echo: bool = True,
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Path]:
    """Write ``table.md``, ``episodes.csv``, ``summary.json`` and the figures to ``out_dir``.

    Returns the paths by kind. ``extra`` is stored under ``"run"`` in the summary (e.g. the
    command line and the models' records).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(ev, reference)
    if extra:
        summary["run"] = dict(extra)
    table = markdown_table(summary)
    paths = {
        "table": write_text_atomic(out / "table.md", "# AUVWaypoint-v0 evaluation\n\n" + table),
        "episodes": write_text_atomic(out / "episodes.csv", episodes_csv(ev)),
        "summary": write_json_atomic(out / "summary.json", _jsonable(summary)),
    }
    paths["trajectories"] = save_trajectories(ev, out / "trajectories.npz")
    if figures:
        for m in ev.missions:
            paths[f"fig6_{m}"] = out / f"fig6_{m}.png"
            fig6(ev, m, paths[f"fig6_{m}"], background=background)
        paths["costs"] = out / "costs.png"
        cost_figure(ev, paths["costs"], reference)
    if echo:
        print(markdown_table(summary, per_mission=False))
        print(f"report written to {out}/")
    return paths


def save_trajectories(ev: Evaluation, path: Path) -> Path:
    """Episode-0 trajectories and current placements as ``.npz`` (for ``auv-gym figures``)."""
    import json

    keys = sorted(ev.trajectories)
    arrays: dict[str, np.ndarray] = {
        f"traj_{k}": ev.trajectories[key] for k, key in enumerate(keys)
    }
    pkeys = sorted(ev.placements)
    for k, key in enumerate(pkeys):
        p = ev.placements[key]
        arrays[f"place_{k}"] = np.full(4, np.nan) if p is None else np.asarray(p, dtype=np.float64)
    arrays["index_json"] = np.array(json.dumps({"trajectories": keys, "placements": pkeys}))

    def write(fh: Any) -> None:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]

    return write_atomic(path, write)


def load_evaluation(out_dir: str | Path) -> Evaluation:
    """Rebuild an :class:`Evaluation` from a report folder written by :func:`write_report`
    (``summary.json``, ``episodes.csv``, ``trajectories.npz``)."""
    import json

    out = Path(out_dir)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    records = []
    with open(out / "episodes.csv", encoding="utf-8", newline="") as fh:
        for row in csv.DictReader(fh):
            legs = [float(row[k]) if row[k] else math.nan for k in row if k.startswith("leg_time_")]
            n_targets = int(row["n_targets"])
            records.append(
                EpisodeRecord(
                    agent=row["agent"], setting=row["setting"], mission=row["mission"],
                    episode=int(row["episode"]), seed=int(row["seed"]), n_targets=n_targets,
                    mission_time=float(row["mission_time"]), cost=float(row["cost"]),
                    cost_time=float(row["cost_time"]), cost_control=float(row["cost_control"]),
                    cost_boundary=float(row["cost_boundary"]),
                    waypoints_reached=int(row["waypoints_reached"]),
                    reached_all=row["reached_all"] == "True", lost=row["lost"] == "True",
                    truncated=row["truncated"] == "True", leg_times=legs[:n_targets],
                )
            )  # fmt: skip
    trajectories: dict[tuple[str, str, str], np.ndarray] = {}
    placements: dict[tuple[str, str], tuple[int, float, float, int] | None] = {}
    with np.load(out / "trajectories.npz", allow_pickle=False) as npz:
        index = json.loads(str(npz["index_json"].item()))
        for k, key in enumerate(index["trajectories"]):
            trajectories[(key[0], key[1], key[2])] = npz[f"traj_{k}"]
        for k, key in enumerate(index["placements"]):
            p = npz[f"place_{k}"]
            placements[(key[0], key[1])] = (
                None if np.isnan(p).any() else (int(p[0]), float(p[1]), float(p[2]), int(p[3]))
            )
    return Evaluation(
        episodes=records,
        agents=list(summary["agents"]),
        settings=[Setting(**s) for s in summary["settings"]],
        missions={k: np.asarray(v, dtype=np.float64) for k, v in summary["missions"].items()},
        n_episodes=int(summary["episodes_per_mission"]),
        seed=int(summary["seed"]),
        base_config=AUVConfig(**summary["base_config"]),
        trajectories=trajectories,
        placements=placements,
        wall_time=dict(summary.get("wall_time_s", {})),
    )


def _jsonable(obj: Any) -> Any:
    """Replace non-finite floats by None (strict JSON) and numpy scalars by Python ones."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# ------------------------------------------------------------------------------ missions
def shipped_missions(folder: str | Path | None = None) -> dict[str, Any]:
    """The SA-planned missions shipped as JSON under ``baselines/missions/`` (by file stem)."""
    from auv_gym.planning import Mission

    root = Path(folder) if folder is not None else MISSIONS_DIR
    files = [p for p in sorted(root.glob("*.json")) if p.name != MANIFEST]
    return {p.stem: Mission.from_json(p) for p in files}


def random_missions(count: int, seed: int, n: int = 15, v_r: float = 2.0) -> dict[str, np.ndarray]:
    """``count`` random feasible missions between the default field's coastal endpoints
    (:func:`auv_gym.planning.random_feasible_mission`, inside the field's bounds)."""
    from auv_gym.fields import UncertaintyField
    from auv_gym.planning import default_endpoints, random_feasible_mission

    _check_int("count", count, 0)
    field_ = UncertaintyField.default()
    start, end = default_endpoints(field_)
    rng = np.random.default_rng(seed)
    return {
        f"random_{k}": random_feasible_mission(start, end, n, v_r, rng, bounds=field_.bounds)
        for k in range(count)
    }


__all__ = [
    "CONFIDENCE",
    "FIG6_SETTINGS",
    "MISSIONS_DIR",
    "REFERENCE_AGENT",
    "Agent",
    "EpisodeRecord",
    "Evaluation",
    "Predictor",
    "Setting",
    "cost_figure",
    "episode_seeds",
    "episodes_csv",
    "evaluate",
    "fig6",
    "load_evaluation",
    "markdown_table",
    "mission_groups",
    "mission_key",
    "mean_ci",
    "random_missions",
    "run_batch",
    "save_trajectories",
    "shipped_missions",
    "stratified_mean_ci",
    "summarize",
    "wilson_ci",
    "write_report",
]
