"""Build and check the informative suite ``informative-v2`` (auv_gym.benchmark.informative_suite).

    python -m baselines.informative.suite define [--force]        # suite.json
    python -m baselines.informative.suite rebuild [--tiers T ...] [--out DIR] [--force]
    python -m baselines.informative.suite rebuild --reduced        # the quick check

``rebuild`` recomputes a tier's references: per mission the paper's and the adaptive
plan, the calibrated budget-aware plan, and every reference agent's episodes on the
suite's seeds (common noise) with each episode's certified bound. ``--reduced``
recomputes the first mission's first two episodes of every agent (the paper's and the
adaptive plan replanned, the budget-aware agent flying the shipped plan: the calibration
search costs minutes) and compares them with the shipped references bit for bit.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.benchmark.informative_suite import (
    INFORMATIVE_TIER_IDS,
    INFORMATIVE_TIERS,
    INFORMATIVE_VERSION,
    REFERENCE_AGENTS,
    InformativeTier,
    check_informative_tier,
    field_sha256,
    informative_dir,
    load_informative_references,
    load_informative_suite,
    references_from_content,
    run_mission,
    strongest_agent,
)
from auv_gym.benchmark.suite import with_sha256
from auv_gym.envs.informative_config import BUDGET_TIERS, InformativeConfig
from auv_gym.io import write_json_atomic
from baselines.informative.agents import GreedyAgent
from baselines.informative.evaluate import (
    SUITE_BANK,
    calibrated_plan,
    plan_tracker,
    suite_field_indices,
    suite_missions,
)
from baselines.informative.paths import LegModel
from baselines.informative.planner import adaptive_plan, paper_plan

#: Episodes per mission (seeds 0 .. EPISODES - 1).
EPISODES = 32
#: Missions of each tier: the default budget has the coastal and two random missions.
TIER_MISSIONS = {
    "informative": ("default", "random-0", "random-1"),
    "informative-short": ("default",),
    "informative-long": ("default",),
}


def define_suite(episodes: int = EPISODES) -> dict[str, Any]:
    """The suite definition's content (with its checksum)."""
    base = InformativeConfig()
    missions = []
    indices = iter(suite_field_indices(base, 2))
    for m in suite_missions(base):
        spec: dict[str, Any] = {"name": m.name, "start": m.start.tolist(), "end": m.end.tolist()}
        if m.name == "default":
            spec["field"] = "default"
        else:
            spec.update(field="random", field_index=next(indices),
                        field_sha256=field_sha256(m.field))  # fmt: skip
        missions.append(spec)
    budgets = {env_id: b for env_id, b in BUDGET_TIERS}
    tiers = {
        t: {"env_id": INFORMATIVE_TIER_IDS[t], "time_budget": budgets[INFORMATIVE_TIER_IDS[t]],
            "missions": list(TIER_MISSIONS[t]), "seeds": list(range(episodes))}
        for t in INFORMATIVE_TIERS
    }  # fmt: skip
    return with_sha256({
        "suite_version": INFORMATIVE_VERSION, **SUITE_BANK, "missions": missions,
        "tiers": tiers,
    })  # fmt: skip


def _agents(
    model: LegModel, cfg: InformativeConfig, plans: Mapping[str, Any], n: int
) -> dict[str, Any]:
    """The reference agents: the three plans tracked by HJB with the shared late-skip
    guard (:func:`~baselines.informative.evaluate.plan_tracker`), and the greedy law."""
    out: dict[str, Any] = {
        kind: plan_tracker(model, np.asarray(plans[kind]), n, cfg)
        for kind in ("paper", "adaptive", "budget_aware")
    }
    out["greedy"] = GreedyAgent(model)
    return out


def rebuild_references(
    tier: str,
    tiers: Mapping[str, InformativeTier] | None = None,
    *,
    shipped_budget_plans: Mapping[str, Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The references content of ``tier`` (without checksum) on ``tiers`` (default: the
    shipped suite). ``shipped_budget_plans`` (mission -> plan) skips the calibration."""
    tier = check_informative_tier(tier)
    if tiers is None:
        tiers, _ = load_informative_suite()
    t = tiers[tier]
    say = log or (lambda _m: None)
    model = LegModel.for_physics(t.config.physics)
    seeds = list(t.seeds)
    agents_out: dict[str, Any] = {a: {"delivered": {}, "reached": {}} for a in REFERENCE_AGENTS}
    bound, plans_out, calib = {}, {}, {}
    for m in t.missions:
        plans: dict[str, Any] = {"paper": paper_plan(m.field, m.start, m.end),
                                 "adaptive": adaptive_plan(m.field, m.start, m.end)}  # fmt: skip
        if shipped_budget_plans is not None:
            plans["budget_aware"] = np.asarray(shipped_budget_plans[m.name])
        else:
            plans["budget_aware"], calib[m.name] = calibrated_plan(m, t.config, model)
        for name, agent in _agents(model, t.config, plans, len(seeds)).items():
            rec = run_mission(agent.act, t.config, m, seeds, bounds=name == "paper")
            agents_out[name]["delivered"][m.name] = rec["delivered"].tolist()
            agents_out[name]["reached"][m.name] = rec["reached"].tolist()
            if name == "paper":
                bound[m.name] = rec["bound"].tolist()
            say(f"{tier} {m.name} {name}: {rec['delivered'].mean():.3f} "
                f"(reached {rec['reached'].mean():.3f})")  # fmt: skip
        plans_out[m.name] = {k: np.asarray(v).tolist() for k, v in plans.items()}
    delivered = {a: {k: np.array(v) for k, v in agents_out[a]["delivered"].items()}
                 for a in REFERENCE_AGENTS}  # fmt: skip
    _, suite_sha = load_informative_suite()
    return {
        "tier": tier, "suite_version": INFORMATIVE_VERSION, "suite_sha256": suite_sha,
        "env_id": INFORMATIVE_TIER_IDS[tier], "time_budget": t.config.time_budget,
        "agents": agents_out, "bound": bound, "plans": plans_out, "calibration": calib,
        "strongest": strongest_agent(delivered),
    }  # fmt: skip


def merge_references(parts: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One tier's references from contents built on disjoint subsets of its missions
    (``rebuild --missions``), in the suite's mission order, the strongest recomputed."""
    tier = parts[0]["tier"]
    if any(p["tier"] != tier for p in parts):
        raise ValueError("merge_references: the parts are of different tiers")
    tiers, _ = load_informative_suite()
    order = [m.name for m in tiers[tier].missions]
    out: dict[str, Any] = {k: v for k, v in parts[0].items() if k != "sha256"}
    out["agents"] = {a: {"delivered": {}, "reached": {}} for a in REFERENCE_AGENTS}
    for key in ("bound", "plans", "calibration"):
        out[key] = {}
    for m in order:
        part = next((p for p in parts if m in p["bound"]), None)
        if part is None:
            raise ValueError(f"merge_references: no part holds mission {m}")
        for a in REFERENCE_AGENTS:
            for kind in ("delivered", "reached"):
                out["agents"][a][kind][m] = part["agents"][a][kind][m]
        for key in ("bound", "plans", "calibration"):
            if m in part[key]:
                out[key][m] = part[key][m]
    delivered = {a: {m: np.array(v) for m, v in out["agents"][a]["delivered"].items()}
                 for a in REFERENCE_AGENTS}  # fmt: skip
    out["strongest"] = strongest_agent(delivered)
    return out


def mission_subset(tier: str, names: Sequence[str]) -> dict[str, InformativeTier]:
    """The shipped suite with ``tier`` cut to the missions ``names``."""
    tiers, _ = load_informative_suite()
    t = tiers[check_informative_tier(tier)]
    keep = tuple(m for m in t.missions if m.name in names)
    if len(keep) != len(set(names)):
        raise ValueError(f"missions {list(names)}: the tier has {[m.name for m in t.missions]}")
    return {**tiers, t.name: InformativeTier(t.name, t.config, keep, t.seeds)}


def reduced_tiers(tier: str, missions: int = 1, episodes: int = 2) -> dict[str, InformativeTier]:
    """The shipped suite with ``tier`` cut to its first missions and episodes."""
    tiers, _ = load_informative_suite()
    t = tiers[check_informative_tier(tier)]
    cut = InformativeTier(t.name, t.config, t.missions[:missions], t.seeds[:episodes])
    return {**tiers, t.name: cut}


def compare_references(content: Mapping[str, Any]) -> list[str]:
    """Mismatches of a (possibly reduced) references content with the shipped file's
    first episodes, bit for bit; ``[]`` when reproduced."""
    new = references_from_content(content)
    old = load_informative_references(new.tier)
    bad = []
    for a in REFERENCE_AGENTS:
        for m, got in new.delivered[a].items():
            k = got.size
            if not np.array_equal(got, old.delivered[a][m][:k]):
                bad.append(f"{new.tier} {m} {a}: delivered {got.tolist()} != "
                           f"{old.delivered[a][m][:k].tolist()}")  # fmt: skip
            if not np.array_equal(new.reached[a][m], old.reached[a][m][:k]):
                bad.append(f"{new.tier} {m} {a}: reached flags differ")
    for m, got in new.bound.items():
        if not np.array_equal(got, old.bound[m][: got.size]):
            bad.append(f"{new.tier} {m}: bound {got.tolist()} differs")
    shipped_plans = old.content["plans"]
    for m, plans in content["plans"].items():
        for kind in ("paper", "adaptive"):
            if not np.array_equal(np.array(plans[kind]), np.array(shipped_plans[m][kind])):
                bad.append(f"{new.tier} {m}: the {kind} plan differs")
    return bad


def check_reduced(
    tier: str, missions: int = 1, episodes: int = 2, log: Callable[[str], None] | None = None
) -> list[str]:
    """Rebuild ``tier``'s reduced references (shipped budget-aware plans) and compare."""
    tier = check_informative_tier(tier)
    shipped = load_informative_references(tier).content["plans"]
    content = rebuild_references(
        tier, reduced_tiers(tier, missions, episodes),
        shipped_budget_plans={m: p["budget_aware"] for m, p in shipped.items()}, log=log,
    )  # fmt: skip
    return compare_references(content)


def write_references(
    content: Mapping[str, Any], out_dir: str | Path | None = None, force: bool = False
) -> Path:
    """Write ``content`` (checksummed) to ``out_dir`` (default: the package data)."""
    folder = Path(out_dir) if out_dir is not None else informative_dir() / "references"
    path = folder / f"{content['tier']}.json"
    if path.exists() and not force:
        raise FileExistsError(f"{path} exists; pass force=True (--force) to replace it")
    folder.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, with_sha256(dict(content)))
    return path


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("command", choices=("define", "rebuild", "merge"))
    ap.add_argument("parts", nargs="*", type=Path, help="merge: references built per mission")
    ap.add_argument(
        "--missions",
        nargs="+",
        default=None,
        help="rebuild only these missions of one tier (then merge the parts)",
    )
    ap.add_argument("--tiers", nargs="+", default=list(INFORMATIVE_TIERS))
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--reduced", action="store_true")
    ap.add_argument("--budget-plans", type=Path, default=None,
                    help="take the calibrated budget-aware plans from this eval_informative.py "
                    "results file instead of recalibrating")  # fmt: skip
    args = ap.parse_args(argv)
    try:
        tiers = [check_informative_tier(t) for t in args.tiers]
    except ValueError as exc:
        print(f"error: --tiers: {exc}", file=sys.stderr)
        return 2
    if args.command == "merge":
        return _merge(args.parts, args.out, args.force)
    if args.command == "define":
        path = (args.out or informative_dir()) / "suite.json"
        if path.exists() and not args.force:
            print(f"error: {path} exists (pass --force)", file=sys.stderr)
            return 2
        write_json_atomic(path, define_suite())
        return 0
    if args.reduced:
        bad = [line for t in tiers for line in check_reduced(t, log=_log)]
        print("\n".join(bad) if bad else f"reproduced: {', '.join(tiers)}")
        return 1 if bad else 0
    folder = args.out or informative_dir() / "references"
    taken = [str(folder / f"{t}.json") for t in tiers if (folder / f"{t}.json").exists()]
    if taken and not args.force:
        print(f"error: {', '.join(taken)} exist (pass --force)", file=sys.stderr)
        return 2
    for t in tiers:
        plans = _budget_plans(args.budget_plans, t) if args.budget_plans else None
        subset = mission_subset(t, args.missions) if args.missions else None
        content = rebuild_references(t, subset, shipped_budget_plans=plans, log=_log)
        print(write_references(content, args.out, args.force))
    return 0


def _merge(paths: Sequence[Path], out: Path | None, force: bool) -> int:
    import json

    parts = [json.loads(p.read_text(encoding="utf-8")) for p in paths]
    print(write_references(merge_references(parts), out, force))
    return 0


def _budget_plans(path: Path, tier: str) -> dict[str, Any]:
    """``tier``'s calibrated budget-aware plans from an ``eval_informative.py`` results
    file (the same :func:`calibrated_plan` on the same seeds: a cache of its output)."""
    import json

    env_id = INFORMATIVE_TIER_IDS[tier]
    rows = json.loads(path.read_text(encoding="utf-8"))["results"]
    return {r["mission"]: r["budget_plan"] for r in rows if r["env_id"] == env_id}


if __name__ == "__main__":
    raise SystemExit(main())
