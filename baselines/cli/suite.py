"""``auv-gym evaluate`` (the README's main job) on the suite, and ``auv-gym suite``.

By default ``auv-gym evaluate`` scores the shipped agents -- the blind HJB feedback, the
heading law and every shipped PPO model (``baselines/models/ppo_*.zip``) -- on the fixed
suite ``waypoint-v1`` with :func:`auv_gym.benchmark.evaluate`, against the references
shipped with the package: no oracle leg is solved. It prints two small tables (the mission
score and the leg score, each with its 95 % interval, per agent and tier) and writes
``suite.json`` (every result) and ``suite.csv`` (one row per agent and tier) to ``--out``
(default ``reports/suite``; existing files are replaced only with ``--force``).
``auv-gym evaluate --full`` is the full evaluation with the oracle
(:mod:`baselines.cli.evaluate`).

``auv-gym suite info`` prints the suite's version, tiers, sizes and reference checksums;
``auv-gym suite rebuild`` recomputes the references (:mod:`baselines.suite`; ``--reduced``
compares a reduced rebuild with the shipped references, as CI does).
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from baselines.cli.args import UsageError, check_out_dir, set_torch_threads

#: The agents the main job scores (shipped PPO models: every ``ppo_*.zip``).
SUITE_AGENTS = "HJB,heading-law,PPO-*"
#: Processes the main job shares its (agent, tier) pairs over by default.
SUITE_WORKERS = max(1, min(2, os.cpu_count() or 1))
#: Where the main job writes its results by default, and the files it writes.
DEFAULT_SUITE_DIR = "reports/suite"
SUITE_FILES = ("suite.json", "suite.csv")
#: Columns of ``suite.csv``.
CSV_COLUMNS = ("agent", "tier", "suite_version", "obs_mode", "score", "ci_low", "ci_high",
               "leg_score", "leg_ci_low", "leg_ci_high", "cost", "reached_rate",
               "time_limit_rate", "lost_rate", "episodes")  # fmt: skip
#: Options of ``auv-gym evaluate`` that only the full evaluation (``--full``) takes.
FULL_ONLY = ("missions_dir", "max_sa", "random", "mission_seed", "dt", "no_figures",
             "all_legs", "oracle_legs", "oracle_settings", "oracle_missions_only", "oracle_h",
             "oracle_n_theta", "oracle_cache_dir")  # fmt: skip


def reject_full_only(args: argparse.Namespace) -> None:
    """A :class:`UsageError` for an option of the full evaluation given without ``--full``
    (their defaults are ``None`` on the evaluate parser, so a given one is not)."""
    given = [n for n in FULL_ONLY if getattr(args, n, None) not in (None, False)]
    if given:
        flag = "--" + given[0].replace("_", "-")
        raise UsageError(
            f"{flag} is an option of the full evaluation: add --full (the default scores the "
            "shipped agents on the suite against its shipped references)"
        )


def suite_agents(names: str | None, models_dir: str | None) -> dict[str, Any]:
    """``{name: LoadedPolicy}`` of ``--agents`` (HJB, heading-law, PPO-<name>, PPO-*, .zip;
    ``None``: :data:`SUITE_AGENTS`, without the models on a core install, with a note)."""
    import importlib.util

    from baselines.cli.evaluate import agent_paths
    from baselines.cli.score import load_policy, load_zip

    paths = agent_paths(SUITE_AGENTS if names is None else names, models_dir)
    try:
        has_sb3 = importlib.util.find_spec("stable_baselines3") is not None
    except ImportError:
        has_sb3 = False
    if names is None and not has_sb3:
        paths = {n: p for n, p in paths.items() if p is None}
        print("the shipped PPO models need stable-baselines3: pip install 'auv_gym[learn]'",
              file=sys.stderr)  # fmt: skip
    out = {}
    for name, path in paths.items():
        if path is None and name.lower() not in ("hjb", "heading-law"):
            raise UsageError(
                f"--agents: {name} needs the full evaluation (--full); the suite scores "
                "HJB, heading-law and models"
            )
        policy = load_policy(name) if path is None else load_zip(path)
        out[name] = policy
    return out


def _row(agent: str, result: Any) -> dict[str, Any]:
    lo, hi = result.ci
    leg_lo, leg_hi = result.leg_ci
    return {"agent": agent, "tier": result.tier, "suite_version": result.suite_version,
            "obs_mode": result.obs_mode, "score": result.score, "ci_low": lo, "ci_high": hi,
            "leg_score": result.leg_score, "leg_ci_low": leg_lo, "leg_ci_high": leg_hi,
            "cost": result.cost, "reached_rate": result.reached_rate,
            "time_limit_rate": result.time_limit_rate, "lost_rate": result.lost_rate,
            "episodes": result.episodes}  # fmt: skip


def csv_text(results: dict[str, dict[str, Any]]) -> str:
    """``suite.csv``: one row per (agent, tier)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for agent, by_tier in results.items():
        for result in by_tier.values():
            writer.writerow(_row(agent, result))
    return buf.getvalue()


def summary_table(results: dict[str, dict[str, Any]], tiers: list[str], track: str) -> str:
    """A plain-text table, agents x tiers, of ``track`` (``score`` or ``leg_score``) with
    its interval."""
    ci = "ci" if track == "score" else "leg_ci"

    def cell(r: Any) -> str:
        lo, hi = getattr(r, ci)
        return f"{getattr(r, track):6.2f} [{lo:.2f}, {hi:.2f}]"

    width = max(len(a) for a in results)
    cols = [max(20, len(t)) for t in tiers]
    lines = ["  ".join([" " * width, *(t.rjust(w) for t, w in zip(tiers, cols, strict=True))])]
    for agent, by_tier in results.items():
        cells = [cell(by_tier[t]).rjust(w) for t, w in zip(tiers, cols, strict=True)]
        lines.append("  ".join([agent.ljust(width), *cells]))
    return "\n".join(lines)


def _check_suite_out(out: Path, force: bool) -> None:
    found = [n for n in SUITE_FILES if (out / n).exists()]
    if found and not force:
        raise UsageError(
            f"--out {str(out)!r} already holds {found[0]}; pass --force to replace it, or "
            "choose another --out"
        )


#: The agents a forked worker scores (set by :func:`score_pairs` before the pool starts).
_AGENTS: dict[str, Any] = {}


def _score_pair(name: str, tier: str, episodes: int | None, seed: int | None) -> Any:
    from baselines.cli.score import score_tiers

    return score_tiers(_AGENTS[name], [tier], episodes, seed)[tier]


def score_pairs(
    agents: dict[str, Any], tiers: list[str], args: argparse.Namespace
) -> dict[str, dict[str, Any]]:
    """``{agent: {tier: BenchmarkResult}}``, the (agent, tier) pairs shared out over
    ``--workers`` forked processes (the models are loaded once, here; the results do not
    depend on the split); one stderr line per agent as it completes."""
    import multiprocessing
    from concurrent.futures import Executor, ProcessPoolExecutor, as_completed

    pairs = [(a, t) for a in agents for t in tiers]
    pairs.sort(key=lambda p: not agents[p[0]].source.endswith(".zip"))  # the slow ones first
    workers = min(args.workers or SUITE_WORKERS, len(pairs))
    fork = "fork" in multiprocessing.get_all_start_methods()
    _AGENTS.clear()
    _AGENTS.update(agents)
    left = {a: len(tiers) for a in agents}
    got: dict[tuple[str, str], Any] = {}
    t0 = time.perf_counter()
    pool: Executor | None = None
    if workers > 1 and fork:
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"))
    try:
        if pool is None:
            done = ((p, _score_pair(*p, args.episodes, args.seed)) for p in pairs)
        else:
            futures = {pool.submit(_score_pair, *p, args.episodes, args.seed): p for p in pairs}
            done = ((futures[f], f.result()) for f in as_completed(futures))
        for pair, result in done:
            got[pair] = result
            left[pair[0]] -= 1
            if not left[pair[0]] and not args.quiet:
                print(f"  {pair[0]}: done at {time.perf_counter() - t0:.0f} s", file=sys.stderr,
                      flush=True)  # fmt: skip
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        _AGENTS.clear()
    return {a: {t: got[(a, t)] for t in tiers} for a in agents}


def cmd_evaluate_suite(args: argparse.Namespace) -> None:
    """The main job: the shipped agents on the suite (module docstring)."""
    import datetime

    from auv_gym.benchmark import SUITE_VERSION
    from auv_gym.io import write_json_atomic, write_text_atomic
    from baselines.cli.score import parse_tiers

    t0 = time.perf_counter()
    reject_full_only(args)
    out = check_out_dir(DEFAULT_SUITE_DIR if args.out is None else args.out)
    _check_suite_out(out, args.force)
    tiers = parse_tiers(args.settings, "--settings")
    agents = suite_agents(args.agents, args.models_dir)
    if any(p.source.endswith(".zip") for p in agents.values()):
        set_torch_threads(args.torch_threads)
    print(f"suite {SUITE_VERSION}: {', '.join(agents)} on {', '.join(tiers)}, against the "
          "shipped references (no oracle solve; --full for the full evaluation)", flush=True)  # fmt: skip
    results = score_pairs(agents, tiers, args)
    wall = time.perf_counter() - t0
    doc = {"suite_version": SUITE_VERSION, "command": shlex.join(["auv-gym", *args.argv]),
           "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
           "wall_time_s": round(wall, 1),
           "agents": {n: {"source": p.source, "obs_mode": p.obs_mode} for n, p in agents.items()},
           "results": {n: {t: r.to_dict() for t, r in by.items()} for n, by in results.items()}}  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / SUITE_FILES[0], doc)
    write_text_atomic(out / SUITE_FILES[1], csv_text(results))
    print("\nmission score [95 % interval] (0 = blind HJB law, 1 = oracle)")
    print(summary_table(results, tiers, "score"))
    print("\nleg score [95 % interval] (single legs, no binding time limit)")
    print(summary_table(results, tiers, "leg_score"))
    print(f"\nwrote {out / SUITE_FILES[0]} and {out / SUITE_FILES[1]} ({wall:.0f} s)")


def cmd_evaluate(args: argparse.Namespace) -> None:
    """``auv-gym evaluate``: the suite by default, the full evaluation with ``--full``."""
    if args.full and args.workers is not None:
        raise UsageError("--workers is an option of the suite (auv-gym evaluate without --full)")
    if not args.full:
        cmd_evaluate_suite(args)
        return
    from baselines.cli.evaluate import cmd_evaluate as full

    full(args)


# ------------------------------------------------------------------ auv-gym suite
def cmd_suite_info(args: argparse.Namespace) -> None:
    """The suite's version, tiers, sizes and reference checksums."""
    from auv_gym.benchmark import SUITE_VERSION, TIER_IDS, TIERS, load_references, load_suite

    suite = load_suite()
    print(f"suite {SUITE_VERSION}: tiers {', '.join(TIERS)}; {suite.mission_episodes} episodes "
          f"per mission, {suite.leg_episodes} per leg; definition sha256 {suite.sha256[:16]}")  # fmt: skip
    for tier in TIERS:
        refs = load_references(tier)
        print(f"  {tier} ({TIER_IDS[tier]}): {len(suite.missions[tier])} missions, "
              f"{len(suite.legs[tier])} legs; references sha256 {refs.sha256[:16]}")  # fmt: skip


def cmd_suite_rebuild(args: argparse.Namespace) -> int:
    """Recompute the references (the blind law to the bit, the oracle to its tolerance):
    every tier's are written (``--out``, default the shipped ones, which need ``--force``);
    with ``--reduced`` a reduced suite is rebuilt and compared with the shipped ones
    instead (exit status 1 when they differ)."""
    from baselines.cli.score import parse_tiers
    from baselines.suite import rebuild_references, references_path, write_references

    tiers = parse_tiers(args.tiers, "--tiers")
    log = None if args.quiet else _log
    if args.reduced:
        from baselines.suite import check_reduced

        failed = False
        for tier in tiers:
            problems = check_reduced(tier, log=log)
            failed = failed or bool(problems)
            print(f"{tier}: " + ("; ".join(problems) if problems else "reproduced"))
        return 1 if failed else 0
    out = None if args.out is None else check_out_dir(args.out)
    for tier in tiers:  # checked before any (long) rebuild
        target = references_path(tier) if out is None else out / f"{tier}.json"
        if target.exists() and not args.force:
            raise UsageError(f"{target} exists; pass --force to replace it")
    for tier in tiers:
        print(f"wrote {write_references(rebuild_references(tier, log=log), out, args.force)}")
    return 0


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def add_suite_parser(sub: Any) -> None:
    """``auv-gym suite {info, rebuild}``."""
    p = sub.add_parser("suite", help="the suite's references: info, rebuild")
    actions = p.add_subparsers(dest="suite_command", required=True)
    q = actions.add_parser("info", help="version, tiers, sizes and checksums")
    q.set_defaults(func=cmd_suite_info)
    q = actions.add_parser("rebuild", help="recompute the blind-law and oracle references")
    q.add_argument("--tiers", default="all", help="tiers to rebuild (default: all)")
    q.add_argument(
        "--reduced",
        action="store_true",
        help="rebuild a reduced suite and compare it with the shipped references "
        "(as CI does; writes nothing)",
    )
    q.add_argument("--out", default=None, help="folder (default: the shipped references)")
    q.add_argument("--force", action="store_true", help="replace existing reference files")
    q.add_argument("--quiet", action="store_true", help="no progress lines")
    q.set_defaults(func=cmd_suite_rebuild)
