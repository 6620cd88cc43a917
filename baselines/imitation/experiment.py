"""The DAgger experiment: train seeds, save each as a PPO zip with its record, score every
seed on the suite (both tracks, every tier) and aggregate over seeds with rliable.

``<out>/models/dagger-s<seed>.zip`` (+ ``.json``, the record: algorithm, observation,
DAgger parameters, pool, labels, wall time) is an ordinary SB3 PPO model:
``auv-gym score <out>/models/dagger-s0.zip --tier all`` scores it. ``<out>/history.csv``
holds the per-round rows (the learning curve against labels and wall time, on the
training missions), ``<out>/scores/dagger-s<seed>.json`` each seed's
:meth:`~auv_gym.benchmark.BenchmarkResult.to_dict` per tier, and ``<out>/aggregate.*`` the
IQM (and median, mean, optimality gap) over seeds x missions (mission track) and seeds x
legs (leg track) with stratified bootstrap intervals, per tier
(:func:`baselines.aggregate.aggregate`; settings ``<tier>-mission`` and ``<tier>-leg``).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from auv_gym.benchmark import TIERS, evaluate
from auv_gym.benchmark.runs import run_items, track_config, track_items
from auv_gym.benchmark.scoring import track_score
from auv_gym.benchmark.suite import load_references, load_suite
from auv_gym.files import read_text
from auv_gym.io import write_json_atomic, write_text_atomic
from baselines.aggregate import aggregate
from baselines.aggregate.report import write_aggregate
from baselines.aggregate.table import ScoreTable
from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT
from baselines.imitation.dagger import DaggerConfig, DaggerResult, make_expert, run_dagger
from baselines.sb3_predict import FastPredictor
from baselines.training.artifacts import save_model_atomic

#: The agent's name in the score tables.
AGENT = "DAgger"
#: Where the suite's rows sit in a :meth:`BenchmarkResult.to_dict`, per track.
TRACK_ROWS = {"mission": "missions", "leg": "legs"}


def record_of(cfg: DaggerConfig, res: DaggerResult, seed: int, expert: Any) -> dict[str, Any]:
    """The model's training record (read by :meth:`baselines.evaluation.Agent.ppo`)."""
    pools = {t: {"missions": len(p.missions), "draw_seeds": list(p.draw_seeds)}
             for t, p in res.pools.items()}  # fmt: skip
    return {
        "algo": "ppo", "method": "dagger", "seed": int(seed),
        "env_kwargs": {"obs_mode": "patch", **dict(cfg.obs)},
        "dagger": cfg.to_dict(), "expert": repr(expert), "pools": pools,
        "labels": sum(len(d) for parts in res.data.values() for d in parts),
        "wall_time_s": round(res.wall_time_s, 1), "torch_threads": 1,
    }  # fmt: skip


def save_policy(path: Path, learner: Any, record: Mapping[str, Any], force: bool) -> Path:
    """The PPO zip and its record beside it (record first; both atomic); an existing
    model is refused unless ``force``."""
    if path.exists() and not force:
        raise FileExistsError(f"{path}: exists (pass force=True to overwrite)")
    write_json_atomic(path.with_suffix(".json"), dict(record))
    return save_model_atomic(learner.model, path)


def load_policy(path: Path) -> tuple[Any, str, dict[str, Any]]:
    """``(predictor, obs_mode, obs_config)`` of a saved model (SB3 ``PPO.load``)."""
    from stable_baselines3 import PPO

    kwargs = json.loads(read_text(path.with_suffix(".json"))).get("env_kwargs") or {}
    obs = {k: v for k, v in kwargs.items() if k != "obs_mode"}
    return FastPredictor(PPO.load(path, device="cpu")), str(kwargs["obs_mode"]), obs


def score_model(path: Path, tiers: Sequence[str] = TIERS, episodes: int | None = None,
                log: Callable[[str], None] | None = None) -> dict[str, Any]:  # fmt: skip
    """Each tier's :meth:`BenchmarkResult.to_dict` of the saved model at ``path``."""
    policy, mode, obs = load_policy(path)
    out = {}
    for tier in tiers:
        r = evaluate(policy, tier=tier, obs_mode=mode, episodes=episodes, obs_config=obs)
        if log is not None:
            log(f"{path.stem}: {r.summary_line()} ({r.wall_time_s:.0f} s)")
        out[tier] = r.to_dict()
    return out


def score_table(scores: Mapping[int, Mapping[str, Any]], agent: str = AGENT) -> ScoreTable:
    """Seeds' suite results -> a table with settings ``<tier>-<track>``, the rows'
    per-mission (per-leg) scores of ``agent``, and the blind law (0) and oracle (1) by
    definition."""
    table = ScoreTable()
    for seed, by_tier in scores.items():
        for tier, res in by_tier.items():
            for track, key in TRACK_ROWS.items():
                setting = f"{tier}-{track}"
                for row in res[key]:
                    src = f"seed {seed} {tier}"
                    table.add((setting, agent, int(seed), row["name"]), float(row["score"]), src)
                    table.add((setting, REFERENCE_AGENT, 0, row["name"]), 0.0, "definition")
                    table.add((setting, ORACLE_AGENT, 0, row["name"]), 1.0, "definition")
    return table


def write_results(
    out: Path, scores: Mapping[int, Mapping[str, Any]], seed: int = 0, agent: str = AGENT
) -> Any:
    """The rliable aggregate (:func:`baselines.aggregate.report.write_aggregate` into
    ``<out>/aggregate/``) and ``<out>/suite_per_seed.csv`` (each seed's whole-suite scores
    per tier, both tracks, with the suite's own intervals); returns the aggregate."""
    table = score_table(scores, agent)
    result = aggregate(table, seed)
    write_aggregate(result, table, out / "aggregate", force=True, plots=False)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["seed", "tier", "score", "ci_low", "ci_high", "leg_score", "leg_ci_low",
                "leg_ci_high", "reached_rate", "time_limit_rate", "cost", "leg_cost"])  # fmt: skip
    for s, by_tier in sorted(scores.items()):
        for tier, r in by_tier.items():
            w.writerow([s, tier, r["score"], *_ci(r["ci"]), r["leg_score"], *_ci(r["leg_ci"]),
                        r["reached_rate"], r["time_limit_rate"], r["cost"], r["leg_cost"]])  # fmt: skip
    write_text_atomic(out / "suite_per_seed.csv", buf.getvalue())
    return result


def saved_scores(out: Path) -> tuple[dict[int, Any], list[dict[str, Any]]]:
    """The per-seed suite results and DAgger histories saved in ``<out>/scores/``."""
    scores: dict[int, Any] = {}
    history: list[dict[str, Any]] = []
    for path in sorted((out / "scores").glob("dagger-s*.json")):
        saved = json.loads(read_text(path))
        scores[int(path.stem.rsplit("-s", 1)[1])] = saved["tiers"]
        history.extend(saved["history"])
    return scores, history


def _ci(ci: Sequence[Any]) -> list[float]:
    return [math.nan if v is None else float(v) for v in ci]


def history_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, keys, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def run_experiment(
    out: Path,
    seeds: Sequence[int],
    cfg: DaggerConfig | None = None,
    *,
    tiers: Sequence[str] = TIERS,
    episodes: int | None = None,
    force: bool = False,
    cache_dir: Any = None,
    log: Callable[[str], None] = print,
) -> Any:
    """Train, save and score every seed (a seed whose model and scores exist is reused),
    then aggregate; returns the :class:`baselines.aggregate.Aggregate`."""
    cfg = cfg or DaggerConfig()
    expert = make_expert(cfg, cache_dir, log)
    pools = cfg.draw_pools()
    for seed in seeds:
        model = out / "models" / f"dagger-s{seed}.zip"
        done = out / "scores" / f"dagger-s{seed}.json"
        if done.is_file() and model.is_file() and not force:
            log(f"dagger seed {seed}: done already ({done})")
            continue
        res = run_dagger(cfg, seed, expert=expert, pools=pools, log=log)
        save_policy(model, res.learner, record_of(cfg, res, seed, expert), force=True)
        tiers_done = score_model(model, tiers, episodes, log)
        write_json_atomic(done, {"history": res.history, "tiers": tiers_done})
    return aggregate_saved(out)


def aggregate_saved(out: Path) -> Any:
    """``history.csv`` and the aggregate of every seed saved in ``out``."""
    scores, history = saved_scores(out)
    if not scores:
        raise ValueError(f"out: no saved seed results in {out / 'scores'}")
    write_text_atomic(out / "history.csv", history_csv(history))
    return write_results(out, scores)


def expert_scores(
    cfg: DaggerConfig,
    tiers: Sequence[str] = ("currents", "strong"),
    episodes: int = 8,
    log: Callable[[str], None] | None = None,
) -> dict[str, dict[str, Any]]:
    """The labeller's own score (the oracle at ``cfg.oracle_h``, the ceiling of what its
    labels teach) on the suite's first ``episodes`` episodes of each mission and leg,
    through the same rollout as a scored policy, against the shipped references (the
    track's score and interval, and each mission's or leg's own score, ``items``)."""
    suite, out = load_suite(), {}
    for tier in tiers:
        refs, row = load_references(tier), {}
        for track in TRACK_ROWS:
            items = track_items(suite, tier, track)
            runs = run_items(make_expert(cfg, None, log), track_config(suite, tier, track),
                             items, episodes)  # fmt: skip
            names = [it.name for it in items]
            blind, oracle = (refs.of(a, track, names, episodes) for a in ("blind", "oracle"))
            costs = [r.mission_cost for r in runs]
            s = track_score(blind, oracle, costs)
            per = {n: track_score([b], [o], [c]).score
                   for n, b, o, c in zip(names, blind, oracle, costs, strict=True)}  # fmt: skip
            row[track] = {"score": s.score, "ci": list(s.ci), "episodes": episodes, "items": per}
        out[tier] = row
        if log is not None:
            log(f"labeller (oracle h={cfg.oracle_h}) {tier}: {row}")
    return out
